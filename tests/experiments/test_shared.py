"""What the experiments share: the one angle wrap of every environment."""

import numpy as np

from peg_utils.experiments.shared import wrap_angle


def test_wrap_angle_is_half_open_minus_pi_to_pi():
    a = np.array([-np.pi, np.pi, 3 * np.pi, -3 * np.pi + 1e-9, 0.1, 2 * np.pi - 0.05])
    out = wrap_angle(a)
    assert ((out >= -np.pi) & (out < np.pi)).all()
    np.testing.assert_allclose(out, [-np.pi, -np.pi, -np.pi, -np.pi + 1e-9, 0.1, -0.05], atol=1e-12)
    np.testing.assert_allclose(np.cos(out), np.cos(a), atol=1e-12)  # the same direction
