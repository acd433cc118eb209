"""MiR episode ends: when a step both reaches the goal and collides, the goal wins (checked last)."""

import numpy as np

from peg_utils.experiments.mir import env as mir_nav
from peg_utils.experiments.mir.env import MirNavEnv

AWAY = [(-2.0, 0.0, 0.0), (0.0, 0.0, 0.0), (-2.0, 2.0, 0.0)]


def test_reaching_the_goal_in_a_colliding_pose_pays_the_goal_reward():
    env = MirNavEnv()
    try:
        # the front scanner (x + 0.43) is past the wall face at x = 2.85: a collision by test (ii);
        # the goal lies 5 cm from the robot's centre
        env.reset(seed=0, options=dict(start_pose=(2.5, -2.5, 0.0), goal=(2.5, -2.45), obstacles=AWAY))
        _, reward, terminated, truncated, info = env.step(np.zeros(2, np.float32))
    finally:
        env.close()
    assert info["collision"] and info["is_success"]
    assert reward == mir_nav.GOAL_REWARD and info["final_status"] == "success"
    assert terminated and not truncated
