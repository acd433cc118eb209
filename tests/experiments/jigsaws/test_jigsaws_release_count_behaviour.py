"""A real-named ratings file must hold exactly the release's trial count: more trials are refused too."""

from pathlib import Path

import pytest

from peg_utils.experiments.jigsaws import data as J

ROOT = Path(__file__).resolve().parents[3]


def test_a_real_file_with_more_trials_than_the_release_is_refused_unless_asked(tmp_path):
    df = J.load_task(ROOT / "data" / "jigsaws_ratings", "Knot_Tying", synthetic=True)
    assert len(df) > J.RELEASE_TRIALS["Knot_Tying"]
    J.write_meta_file(df, tmp_path / "meta_file_Knot_Tying.txt")  # written under the release's name
    with pytest.raises(ValueError, match=f"{len(df)} trials, the JIGSAWS release has 36 for Knot_Tying"):
        J.load_task(tmp_path, "Knot_Tying")
    assert len(J.load_task(tmp_path, "Knot_Tying", allow_subset=True)) == len(df)
