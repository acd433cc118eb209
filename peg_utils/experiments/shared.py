"""What the experiment environments share (no section imports another; they import this)."""

from __future__ import annotations

import numpy as np


def wrap_angle(a):
    """Wrap angle(s) in radians to [-pi, pi) (robo-gym's ``normalize_angle_rad`` convention).

    Returns a numpy float for a scalar, an array for an array.
    """
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi
