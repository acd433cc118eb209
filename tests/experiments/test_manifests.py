"""The committed demonstrations are checked against their manifests: a truncated or edited file,
NaN or a duplicated row is an error naming the file, never a silent partial load."""

import shutil

import numpy as np
import pandas as pd
import pytest

from peg_utils.experiments.car2d import demos as car2d_demos
from peg_utils.experiments.driving import demos as driving_demos
from peg_utils.experiments.grid import demos as grid_demos
from peg_utils.experiments.mir import demos as mir_demos
from peg_utils.experiments.shared import MANIFEST, record_files, verify_files


def copy_of(folder, tmp_path):
    return shutil.copytree(folder, tmp_path / folder.name)


@pytest.mark.parametrize("folder", [car2d_demos.DEMO_DIR, driving_demos.DEFAULT_DIR, grid_demos.DATA_DIR,
                                    mir_demos.DEMO_DIR], ids=lambda p: p.name)
def test_every_committed_folder_matches_its_manifest(folder):
    import json

    names = json.loads((folder / MANIFEST).read_text())["files"]
    verify_files(folder, names, "regenerate")
    assert set(names) == {p.name for p in folder.iterdir() if p.name not in (MANIFEST, "README.md")}


def test_a_truncated_car2d_demo_is_named(tmp_path):
    folder = copy_of(car2d_demos.DEMO_DIR, tmp_path)
    lines = (folder / "demo_0.csv").read_text().splitlines(keepends=True)
    (folder / "demo_0.csv").write_text("".join(lines[:56]))  # cut at a line boundary: 55 of 107 rows
    with pytest.raises(ValueError, match=r"demo_0.csv differs from .*holding 107 rows.*truncated or edited"):
        car2d_demos.load_demos(folder)


def test_grid_scores_and_demonstrations_must_agree(tmp_path):
    folder = copy_of(grid_demos.DATA_DIR, tmp_path)
    file = grid_demos.path(5, 0.2, folder)
    with np.load(file) as f:
        arrays = {k: f[k] for k in f.files}
    arrays["Z"] = arrays["Z"][:-2]  # two score rows fewer than demonstrations
    np.savez_compressed(file, **arrays)
    with pytest.raises(ValueError, match="grid5_p0.2.npz differs from"):
        grid_demos.load(5, 0.2, folder)
    record_files(folder, {file.name: "tampered"})  # even with a manifest that agrees
    with pytest.raises(ValueError, match="demonstrations but .* score rows"):
        grid_demos.load(5, 0.2, folder)


def test_driving_nan_and_duplicated_rows_are_refused(tmp_path):
    folder = copy_of(driving_demos.DEFAULT_DIR, tmp_path)
    meta, demos = driving_demos.load(folder)
    bad = demos[0].copy()
    bad.loc[3, "speed"] = np.nan
    driving_demos.save(meta, [bad, *demos[1:]], folder, force=True)  # the manifest follows the file
    with pytest.raises(ValueError, match="finite and t increasing"):
        driving_demos.load(folder)
    doubled = pd.concat([demos[0].iloc[:5], demos[0].iloc[4:]], ignore_index=True)
    driving_demos.save(meta, [doubled, *demos[1:]], folder, force=True)
    with pytest.raises(ValueError, match="finite and t increasing"):
        driving_demos.load(folder)
    index = folder / "index.csv"
    index.write_text(index.read_text() + meta.iloc[[0]].to_csv(header=False, index=False))
    with pytest.raises(ValueError, match="listed twice"):
        driving_demos.load(folder)


def test_mir_nan_states_are_refused_and_force_rewrites_the_manifest(tmp_path):
    folder = copy_of(mir_demos.DEMO_DIR, tmp_path)
    demos = mir_demos.load_demos(folder)
    demos[0]["states"] = demos[0]["states"].copy()
    demos[0]["states"][2, 5] = np.nan
    for d in demos:  # back to the generator's types
        d.update(outcome=str(d["outcome"]), seed=int(d["seed"]), checkpoint_steps=int(d["checkpoint_steps"]))
    mir_demos.save(demos, folder, {"note": "test"}, force=True)
    with pytest.raises(ValueError, match="finite"):
        mir_demos.load_demos(folder)
    (folder / MANIFEST).unlink()
    with pytest.raises(ValueError, match="no manifest.json"):
        mir_demos.load_demos(folder)


def test_an_edit_that_keeps_the_size_is_caught_by_the_sha256(tmp_path):
    """One digit changed in place: the size still matches the manifest, only the hash can tell."""
    folder = copy_of(car2d_demos.DEMO_DIR, tmp_path)
    text = (folder / "scores.csv").read_text()
    k = next(i for i, ch in enumerate(text) if ch in "12345678" and i > text.index("\n"))
    edited = text[:k] + str(int(text[k]) + 1) + text[k + 1:]
    (folder / "scores.csv").write_text(edited)
    assert len(edited.encode()) == len(text.encode())
    with pytest.raises(ValueError, match=r"scores.csv differs from .*truncated or edited"):
        verify_files(folder, ["scores.csv"], "regenerate")
