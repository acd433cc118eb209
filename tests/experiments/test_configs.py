"""One configuration per experiment: the budgets carry the same keys, fast never exceeds full (nor full
the paper's budget, where an experiment has one), every setting is read by the code, and the resolved
configuration goes into metrics.json."""

import dataclasses
import json
import re
from numbers import Number
from pathlib import Path

import pytest

from peg_utils import repro
from peg_utils.experiments.car2d import experiment as car2d
from peg_utils.experiments.driving import analysis as driving
from peg_utils.experiments.grid import experiment as grid
from peg_utils.experiments.jigsaws import analysis as jigsaws
from peg_utils.experiments.mir import budgets as mir

EXPERIMENTS = {"grid": grid, "car2d": car2d, "mir": mir, "jigsaws": jigsaws}


def at_most(fast, full, where):
    """fast <= full for every number, recursively through dicts with the same keys; a tuple of sizes
    (a grid of values to run) at fast is a subset of the one at full; layer widths are no wider."""
    if isinstance(fast, dict):
        assert fast.keys() == full.keys(), f"{where}: the budgets have different keys"
        for k in fast:
            at_most(fast[k], full[k], f"{where}.{k}")
    elif isinstance(fast, Number) and not isinstance(fast, bool):
        assert fast <= full, f"{where}: fast {fast} > full {full}"
    elif where.endswith("reward_hidden"):  # layer widths: as many layers, none wider
        assert len(fast) == len(full) and all(a <= b for a, b in zip(fast, full)), f"{where}: fast {fast} > {full}"
    elif isinstance(fast, tuple) and fast and all(isinstance(v, Number) for v in fast + tuple(full)):
        assert set(fast) <= set(full), f"{where}: fast {fast} is not a subset of full {full}"
    else:
        assert fast == full, f"{where}: a setting that is not a size must not change with the budget"


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_budgets_share_keys_and_fast_is_at_most_full(name):
    configs = EXPERIMENTS[name].CONFIGS
    assert {"fast", "full"} <= set(configs) <= set(repro.BUDGETS)
    fast, full = (dataclasses.asdict(configs[b]) for b in ("fast", "full"))
    at_most(fast, full, name)
    assert fast != full, "the fast budget must be smaller somewhere"
    if "paper" in configs:
        at_most(full, dataclasses.asdict(configs["paper"]), f"{name} (full vs paper)")


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_the_paper_budget_is_its_own_config_or_falls_back_to_full(name):
    configs = EXPERIMENTS[name].CONFIGS
    assert EXPERIMENTS[name].config("paper") is configs.get("paper", configs["full"])


def test_the_mir_paper_budget_has_the_papers_3e6_steps():
    assert mir.CONFIGS["paper"].ppo_steps == 3_000_000 and mir.CONFIGS["paper"].td3_steps == 3_000_000


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_config_follows_peg_budget_and_rejects_unknown(name, monkeypatch):
    module = EXPERIMENTS[name]
    monkeypatch.setenv("PEG_BUDGET", "fast")
    assert module.config() is module.CONFIGS["fast"]
    with pytest.raises(ValueError, match="budget must be one of"):
        module.config("huge")


def test_metrics_record_the_resolved_config(tmp_path, monkeypatch):
    monkeypatch.setenv("PEG_RESULTS_DIR", str(tmp_path))
    cfg = car2d.config("full")
    path = repro.write_metrics("02_x", [{"key": "k", "label": "K", "paper": None, "reproduced": 1, "unit": ""}],
                               config=cfg)
    recorded = json.loads(path.read_text())["config"]
    assert recorded["timesteps"] == car2d.CONFIGS["full"].timesteps and recorded["reward_hidden"] == [200, 200]
    assert recorded["ppo"]["gamma"] == 0.99 and recorded["eps"] == car2d.EPS


ROOT = Path(__file__).resolve().parents[2]
CODE = "\n".join(p.read_text() for p in [*(ROOT / "peg_utils").rglob("*.py"), *(ROOT / "notebooks").glob("*.ipynb")])


def unread_fields(config_class, code: str = CODE) -> list[str]:
    """Config fields that no code reads (as ``.name`` or a job's ``setting("name")``): recorded in
    metrics.json, yet changing one could change nothing."""
    return [f.name for f in dataclasses.fields(config_class)
            if not re.search(rf"\.{f.name}\b|setting\([\"']{f.name}[\"']", code)]


@pytest.mark.parametrize("module", [grid, car2d, mir, jigsaws, driving], ids=lambda m: m.__name__.split(".")[-2])
def test_every_recorded_setting_is_read_by_the_code(module):
    assert unread_fields(module.Config) == []


def test_an_unread_setting_is_found():
    @dataclasses.dataclass
    class Planted:
        eps: float = 0.1
        never_read_anywhere: int = 3

    assert unread_fields(Planted) == ["never_read_anywhere"]
