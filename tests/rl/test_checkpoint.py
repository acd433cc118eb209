"""A training run stopped and resumed from its checkpoint ends bit for bit where an uninterrupted one does."""

from pathlib import Path

import numpy as np
import pytest
import torch
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.noise import NormalActionNoise

from peg_utils.experiments.mir.env import MirNavEnv
from peg_utils.rl import checkpoint as ckpt
from peg_utils.rl.sb3 import LearnedRewardVecEnv, SuccessCurve, train

SETTINGS = {
    "TD3": {"total": 300, "kwargs": lambda: {"learning_starts": 50, "buffer_size": 300, "batch_size": 32,
                                            "policy_kwargs": {"net_arch": [16, 16]},
                                            "action_noise": NormalActionNoise(np.zeros(2), 0.3 * np.ones(2))}},
    "PPO": {"total": 512, "kwargs": lambda: {"n_steps": 64, "batch_size": 32, "policy_kwargs": {"net_arch": [16, 16]}}},
}


class StoppingCurve(SuccessCurve):
    """A learning curve that stops training (KeyboardInterrupt) once ``at`` steps are done while ``flag`` exists."""

    def __init__(self, total: int, at: int, flag: Path):
        super().__init__(MirNavEnv, total, n_points=2, n_episodes=1, seed=60_000)
        self.at, self.flag = at, str(flag)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.at and Path(self.flag).exists():
            raise KeyboardInterrupt("stopped mid-run")
        return super()._on_step()


def run(algo, curve, **extra):
    venv = make_vec_env(MirNavEnv, n_envs=2, seed=0)
    if algo == "TD3":  # one of the two on a learned reward, whose env wrapper must travel too
        venv = LearnedRewardVecEnv(venv, lambda X: -X[:, 0] / 10, 0.99, (-1.0, 0.0))
    model = train(algo, venv, SETTINGS[algo]["total"], seed=3, progress=False, callback=curve,
                  **SETTINGS[algo]["kwargs"](), **extra)
    return {k: v.clone() for k, v in model.policy.state_dict().items()}


@pytest.mark.parametrize("algo", SETTINGS)
def test_a_run_resumed_from_its_checkpoint_equals_an_uninterrupted_one(algo, tmp_path):
    total, flag, path = SETTINGS[algo]["total"], tmp_path / "stop", tmp_path / "run.pkl"
    straight = StoppingCurve(total, total // 2, flag)
    expected = run(algo, straight)

    flag.touch()
    with pytest.raises(KeyboardInterrupt):
        run(algo, StoppingCurve(total, total // 2, flag), checkpoint=path, checkpoint_seconds=0.05)
    flag.unlink()
    saved = ckpt.load(path)
    assert 0 < saved["model"].num_timesteps < total  # stopped in the middle, after a checkpoint
    at_checkpoint = {k: v.clone() for k, v in saved["model"].policy.state_dict().items()}
    np.random.seed(12345)   # the generators elsewhere: the checkpoint must set them back
    torch.manual_seed(12345)

    resumed_curve = StoppingCurve(total, total // 2, flag)
    resumed = run(algo, resumed_curve, checkpoint=path, checkpoint_seconds=0.05)
    assert resumed.keys() == expected.keys()
    assert all(torch.equal(resumed[k], expected[k]) for k in expected)
    assert resumed_curve.points == straight.points and len(resumed_curve.points) == 2
    assert not all(torch.equal(resumed[k], at_checkpoint[k]) for k in resumed)  # it trained on from there


def test_a_damaged_checkpoint_is_named(tmp_path):
    path = tmp_path / "run.pkl"
    path.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a readable training checkpoint"):
        ckpt.load(path)
