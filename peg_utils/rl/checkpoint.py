"""Training checkpoints: a run longer than one sitting goes on where it stopped, to the same result.

`sb3.train` with a ``checkpoint`` file saves the whole training state there at the start of a rollout
(after the previous update), at most every ``CHECKPOINT_SECONDS``: the sb3 model with its envs, replay
buffer and optimisers, the caller's callback's own state (e.g. a learning curve's points), numpy's, torch's and Python's
global generators, and the wall seconds trained so far (cloudpickle; the file is replaced atomically).
A later `sb3.train` with the same file loads it and trains the remaining steps, so the finished model is
the one an uninterrupted run gives, bit for bit (tests/rl/test_checkpoint.py). `rl.runs.run_parallel`
names the file of each job it saves (``$PEG_CHECKPOINT``, beside the job's record) and removes it once
the record is written.
"""

from __future__ import annotations

import random
import time
from pathlib import Path

import numpy as np

#: The variable that names a cached job's checkpoint file (set by `rl.runs.run_parallel` while the job runs).
CHECKPOINT_VARIABLE = "PEG_CHECKPOINT"
#: Wall seconds between two checkpoints of a run.
CHECKPOINT_SECONDS = 600.0


#: What sb3 gives a callback when training starts or steps; a resumed run gives them again.
_GIVEN = ("model", "training_env", "logger", "parent", "locals", "globals")


def callback_state(callback) -> dict | None:
    """A callback's own state: its attributes but those sb3 gives it (`_GIVEN`)."""
    return None if callback is None else {k: v for k, v in vars(callback).items() if k not in _GIVEN}


def save(path: Path | str, model, callback, trained_seconds: float) -> None:
    """Write the training state (module doc) to ``path``."""
    import cloudpickle
    import torch

    from ..io import atomic_write

    state = {"model": model, "callback": callback_state(callback), "trained_seconds": trained_seconds,
             "random": (np.random.get_state(), torch.get_rng_state(), random.getstate())}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, cloudpickle.dumps(state))


def load(path: Path | str) -> dict:
    """The state `save` wrote, with the global generators set back to where they were."""
    import pickle

    import torch

    try:
        state = pickle.loads(Path(path).read_bytes())
    except Exception as exc:  # a truncated or foreign file: name it, do not guess
        raise ValueError(f"{path} is not a readable training checkpoint ({exc}); remove it to train from the "
                         "start") from None
    numpy_state, torch_state, python_state = state.pop("random")
    np.random.set_state(numpy_state)
    torch.set_rng_state(torch_state)
    random.setstate(python_state)
    return state


def checkpointer(path: Path | str, callback, trained_seconds: float = 0.0, seconds: float = CHECKPOINT_SECONDS):
    """An sb3 callback that `save`s to ``path`` at a rollout's start, at most every ``seconds`` (the first time
    ``seconds`` after training starts), with ``callback`` and the wall seconds trained, ``trained_seconds``
    before this call included; its ``trained_seconds()`` gives them at any time."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Checkpointer(BaseCallback):
        def _on_training_start(self) -> None:
            self.start = self.last = time.perf_counter()
            self.saved_at = self.num_timesteps  # a resumed run's state is on disk already

        def trained_seconds(self) -> float:
            return trained_seconds + time.perf_counter() - self.start

        def _on_rollout_start(self) -> None:
            now = time.perf_counter()
            if now - self.last >= seconds and self.num_timesteps != self.saved_at:
                save(path, self.model, callback, self.trained_seconds())
                self.last, self.saved_at = time.perf_counter(), self.num_timesteps

        def _on_step(self) -> bool:
            return True

    return Checkpointer()
