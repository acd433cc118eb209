"""Survey schema: driving since birth is impossible but years_driving may equal age (not exceed it)."""

import numpy as np
import pytest

from peg_utils.experiments.driving import survey as sv

VIDEOS = {1: np.tile([-0.7, 0.9, 0.0], (5, 1)), 2: np.tile([-0.9, -0.5, 0.0], (5, 1)),
          3: np.tile([-0.8, -0.8, -0.76], (5, 1))}


def test_years_driving_equal_to_age_is_valid_but_beyond_it_is_not():
    study = sv.simulate_study(VIDEOS, seed=3)
    equal = study.copy()
    equal.loc[0, "years_driving"] = equal.loc[0, "age"]
    assert sv.validate_survey(equal).loc[0, "years_driving"] == equal.loc[0, "age"]
    beyond = study.copy()
    beyond.loc[0, "years_driving"] = beyond.loc[0, "age"] + 1
    with pytest.raises(ValueError, match="row 1 .*years_driving .*exceeds the participant's age"):
        sv.validate_survey(beyond)
