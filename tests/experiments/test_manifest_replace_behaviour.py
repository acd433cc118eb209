"""Manifests: ``record_files(..., replace=True)`` starts a new manifest, dropping entries of old files."""

import json

import pytest

from peg_utils.experiments.shared import MANIFEST, record_files, verify_files


def test_a_replacing_record_forgets_the_files_of_the_previous_set(tmp_path):
    (tmp_path / "old.csv").write_text("1\n")
    (tmp_path / "new.csv").write_text("2\n")
    record_files(tmp_path, {"old.csv": "1 row"})
    record_files(tmp_path, {"new.csv": "1 row"})  # an update keeps old.csv
    assert set(json.loads((tmp_path / MANIFEST).read_text())["files"]) == {"old.csv", "new.csv"}
    record_files(tmp_path, {"new.csv": "1 row"}, replace=True)
    assert set(json.loads((tmp_path / MANIFEST).read_text())["files"]) == {"new.csv"}
    verify_files(tmp_path, ["new.csv"], "make demos")
    with pytest.raises(ValueError, match="old.csv is not recorded"):
        verify_files(tmp_path, ["old.csv"], "make demos")
