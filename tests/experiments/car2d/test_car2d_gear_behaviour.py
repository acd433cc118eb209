"""The 2-D car's gear: a centred gear input (a1 = 0) drives forward (u2 = +1 iff a1 >= 0)."""

import pytest

from peg_utils.experiments.car2d import env as car2d


def test_a_zero_gear_input_selects_the_forward_gear():
    env = car2d.Car2DEnv(noise_std=0.0, start_jitter=0.0)
    env.reset(options={"state": (5.0, 6.0, 0.0, 0.0, 0.0)})
    obs, *_ = env.step([1.0, 0.0, 0.0])
    assert obs[7] == pytest.approx(car2d.A_MAX)  # v' = u1 u2 = A_MAX * (+1)
    assert obs[3] == pytest.approx(car2d.DT * car2d.A_MAX)  # the car speeds up forwards
    obs, *_ = env.step([1.0, -1e-6, 0.0])  # any negative gear input is reverse
    assert obs[7] == pytest.approx(-car2d.A_MAX)
