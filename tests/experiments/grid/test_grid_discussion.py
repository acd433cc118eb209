"""Notebook 01's generated discussion: the 15x15 diagnosis follows the ablation's numbers, both ways."""

import pandas as pd

from peg_utils.experiments.grid import discussion as gd

SPACING = pd.DataFrame({"mean r, reached the goal": [0.2, 0.09], "mean r, did not": [-0.8, -0.74]},
                       index=["peglearn", "manual"])
IRL = {"maxent": 0.51, "mce": 0.55}


def ablation(rescaled, longer, main=(0.34, 0.21)) -> pd.DataFrame:
    return pd.DataFrame({"peglearn": [main[0], rescaled[0], longer[0]], "manual": [main[1], rescaled[1], longer[1]]},
                        index=["(a) main", "(b) scores rescaled to [-1, 1]", "(c) 2x episodes"])


def test_a_rescaling_that_lifts_both_while_training_longer_does_not_is_read_as_the_scores_scale():
    text = gd._large_grid_diagnosis(ablation((0.60, 0.61), (0.32, 0.22)), 0.10, 0.80, SPACING, IRL)
    assert "Diagnosis: the scale of the demonstration scores" in text and "both rise by at least 0.26" in text
    assert "level with or above IRL" in text and "0.51 / 0.55 (MaxEnt IRL / MCE IRL)" in text
    assert "reached the goal score 0.20 and 0.09" in text
    below = gd._large_grid_diagnosis(ablation((0.45, 0.40), (0.32, 0.22)), 0.10, 0.80, SPACING, IRL)
    assert "still below IRL" in below


def test_no_single_cause_is_named_when_the_ablation_does_not_isolate_one():
    for rescaled, longer in (((0.36, 0.22), (0.32, 0.22)),   # rescaling lifts one method only
                             ((0.60, 0.61), (0.55, 0.50))):  # training longer helps too
        text = gd._large_grid_diagnosis(ablation(rescaled, longer), 0.10, 0.80, SPACING, IRL)
        assert "does not isolate one cause" in text and "Diagnosis" not in text
