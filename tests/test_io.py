"""Every writer on a full disk: the old files stay byte-identical and no temp file is left.

A full disk is simulated with the file-size limit (RLIMIT_FSIZE) of a child process: a write past
the limit fails half-way with EFBIG, as a write to a full disk fails with ENOSPC, after part of the
file is on disk. Each writer first writes a folder normally, then rewrites it with changed content
(``--force`` / ``overwrite=True``) under a limit smaller than its largest file.
"""

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from peg_utils import io
from peg_utils.repro import ROOT


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def leftovers(folder: Path) -> list:
    """Temp files or staging folders a writer left beside or inside ``folder``."""
    return [p for p in folder.parent.rglob("*") if p.name.endswith((".tmp", ".staging"))]


def run_on_a_full_disk(code: str, limit: int) -> subprocess.CompletedProcess:
    """Run ``code`` in a child whose files cannot grow past ``limit`` bytes; it must fail with OSError."""
    import resource

    def limited():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a failed write, not a killed process
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONDONTWRITEBYTECODE": "1", "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, preexec_fn=limited,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0 and ("OSError" in proc.stderr or "File too large" in proc.stderr), \
        (proc.returncode, proc.stdout[-1000:], proc.stderr[-2000:])
    return proc


# ---- the primitives ------------------------------------------------------------------------------

def test_atomic_write_replaces_or_keeps_the_old_file(tmp_path):
    path = io.atomic_write(tmp_path / "a.txt", "old")
    with pytest.raises(RuntimeError):
        io.atomic_write(path, lambda fh: (fh.write(b"half"), (_ for _ in ()).throw(RuntimeError("disk"))))
    assert path.read_text() == "old" and leftovers(path) == []
    io.atomic_write(path, b"new")
    assert path.read_text() == "new" and oct(path.stat().st_mode & 0o777) == oct(0o666 & ~current_umask())


def current_umask() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("Umask:"):
            return int(line.split()[1], 8)
    pytest.skip("no /proc/self/status")


def test_importing_the_package_leaves_the_umask_alone():
    out = subprocess.run([sys.executable, "-c", "import os; os.umask(0o027); import peg_utils.io, peg_utils.repro; "
                          "print(oct(os.umask(0)))"], capture_output=True, text=True, env={**os.environ,
                          "PYTHONPATH": str(ROOT)}, check=True).stdout.strip()
    assert out == "0o27"


def test_replace_files_writes_all_or_none(tmp_path):
    a, b = io.atomic_write(tmp_path / "a", "A"), io.atomic_write(tmp_path / "b", "B")

    def fails(fh):
        fh.write(b"partial")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError):
        io.replace_files({a: "new A", b: fails})
    assert (a.read_text(), b.read_text()) == ("A", "B") and leftovers(a) == []
    assert io.replace_files({a: "new A", b: b"new B"}) == [a, b] and b.read_text() == "new B"


def test_a_staged_folder_replaces_its_set_whole_or_not_at_all(tmp_path):
    folder = tmp_path / "demos"
    with io.staged_folder(folder, replaces="demo_*.csv") as stage:
        for k in range(3):
            (stage / f"demo_{k}.csv").write_text(f"v1 {k}")
    before = snapshot(folder)
    with pytest.raises(FileExistsError, match="demo_0.csv exists"):
        with io.staged_folder(folder, replaces="demo_*.csv", force=False):
            pass
    with pytest.raises(KeyboardInterrupt):
        with io.staged_folder(folder, replaces="demo_*.csv") as stage:
            (stage / "demo_0.csv").write_text("v2")
            raise KeyboardInterrupt
    assert snapshot(folder) == before and leftovers(folder) == []
    with io.staged_folder(folder, replaces="demo_*.csv") as stage:  # a smaller set: the stale file goes
        for k in range(2):
            (stage / f"demo_{k}.csv").write_text(f"v2 {k}")
    assert snapshot(folder) == {Path("demo_0.csv"): b"v2 0", Path("demo_1.csv"): b"v2 1"}


# ---- every writer of the package, on a full disk ------------------------------------------------

def check_full_disk(folder: Path, code: str, limit: int = 2000) -> None:
    before = snapshot(folder)
    assert before, "nothing was written first"
    run_on_a_full_disk(code, limit)
    assert snapshot(folder) == before, "a file was changed or lost"
    assert leftovers(folder) == []


def test_car2d_demos_on_a_full_disk(tmp_path):
    from peg_utils.experiments.car2d import demos as D

    out = tmp_path / "car2d"
    D.save(D.load_demos(), out)
    check_full_disk(out, f"""
        from peg_utils.experiments.car2d import demos as D
        ds = D.load_demos({str(out)!r})
        for d in ds:
            d["x"] += 0.001
        D.save(ds, {str(out)!r}, force=True)""")


def plain(demo: dict) -> dict:
    """A loaded MiR demo with its scalars as Python ints again (as the generator has them)."""
    return {**demo, "seed": int(demo["seed"]), "checkpoint_steps": int(demo["checkpoint_steps"])}


def test_mir_demos_on_a_full_disk(tmp_path):
    import json

    from peg_utils.experiments.mir import demos as D

    out = tmp_path / "mir"
    meta = {k: v for k, v in json.loads((D.DEMO_DIR / "demos.json").read_text()).items() if k != "demos"}
    D.save([plain(d) for d in D.load_demos()[:4]], out, meta)
    check_full_disk(out, f"""
        import json
        from peg_utils.experiments.mir import demos as D
        ds = D.load_demos({str(out)!r})
        for d in ds:
            d.update(states=d["states"] + 1, seed=int(d["seed"]), checkpoint_steps=int(d["checkpoint_steps"]))
        D.save(ds, {str(out)!r}, {meta!r}, force=True)""")


def test_driving_demos_on_a_full_disk(tmp_path):
    from peg_utils.experiments.driving import demos as D

    out = tmp_path / "driving"
    meta, ds = D.load()
    D.save(meta, ds, out)
    check_full_disk(out, f"""
        from peg_utils.experiments.driving import demos as D
        meta, ds = D.load({str(out)!r})
        D.save(meta, [d + 1 for d in ds], {str(out)!r}, force=True)""")


def test_grid_demos_on_a_full_disk(tmp_path):
    from peg_utils.experiments.grid import demos as D

    out = tmp_path / "grid"
    for p in (0.1, 0.2):
        D.save(D.load(8, p), D.path(8, p, out))
    check_full_disk(out, f"""
        from peg_utils.experiments.grid import demos as D
        for p in (0.1, 0.2):
            d = D.load(8, p, {str(out)!r})
            d.Z.iloc[:, 0] += 1
            D.save(d, D.path(8, p, {str(out)!r}), force=True)""", limit=1500)


def test_jigsaws_meta_file_on_a_full_disk(tmp_path):
    from peg_utils.experiments.jigsaws import data as J

    df = J.load_task(ROOT / "data" / "jigsaws_ratings", "Knot_Tying", synthetic=True)
    path = J.write_meta_file(df, tmp_path / "meta" / "meta_file_Knot_Tying.txt")
    check_full_disk(path.parent, f"""
        from peg_utils.experiments.jigsaws import data as J
        df = J.load_task({str(ROOT / "data" / "jigsaws_ratings")!r}, "Knot_Tying", synthetic=True)
        J.write_meta_file(df.iloc[::-1], {str(path)!r}, header="reordered", overwrite=True)""", limit=500)


def test_survey_file_on_a_full_disk(tmp_path):
    from peg_utils.experiments.driving import survey as S

    df = S.load_survey(ROOT / "data" / "survey" / "simulated_study.csv", drop_failed=False)
    path = S.save_survey(df, tmp_path / "survey" / "study.csv")
    check_full_disk(path.parent, f"""
        from peg_utils.experiments.driving import survey as S
        df = S.load_survey({str(path)!r}, drop_failed=False)
        S.save_survey(df.iloc[::-1], {str(path)!r}, overwrite=True)""", limit=4096)


def test_metrics_and_summary_on_a_full_disk(tmp_path, monkeypatch):
    from peg_utils import repro

    env = {"PEG_RESULTS_DIR": str(tmp_path / "results"), "PEG_BUDGET": "fast"}
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    rows = [{"key": f"k{i}", "label": "x" * 200, "paper": 1.0, "reproduced": 1.0, "unit": ""} for i in range(20)]
    repro.write_metrics("01_x", rows)
    repro.build_summary()
    check_full_disk(tmp_path / "results", """
        from peg_utils import repro
        rows = [{"key": f"k{i}", "label": "y" * 200, "paper": 1.0, "reproduced": 2.0, "unit": ""}
                for i in range(20)]
        repro.write_metrics("01_x", rows)""")
    check_full_disk(tmp_path / "results", """
        from peg_utils import repro
        repro.build_summary()""")
