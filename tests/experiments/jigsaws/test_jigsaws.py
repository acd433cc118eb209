"""JIGSAWS ratings: the loader (release format, malformed files), the synthetic sample, the data-source
choice, the analysis helpers, the paper transcription in notebook 05 and - when the licensed release files
are available (``JIGSAWS_DIR``) - the real data (skipped cleanly otherwise)."""

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import networkx as nx
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peg_utils.analysis import bootstrap_edges, compare_edges
from peg_utils.experiments.jigsaws import analysis as A
from peg_utils.experiments.jigsaws import data as J
from peg_utils.peglearn import dag_weights, learn_graph

ROOT = Path(__file__).resolve().parents[3]
REAL_DIR = Path(os.environ.get("JIGSAWS_DIR") or ROOT.parent / "shared" / "jigsaws")
NOTEBOOK = ROOT / "notebooks" / "05_jigsaws.ipynb"
SYNTHETIC_TRIALS = {"Knot_Tying": 38, "Needle_Passing": 36, "Suturing": 38}
real = pytest.mark.skipif(not all((REAL_DIR / f"meta_file_{t}.txt").is_file() for t in J.TASKS),
                          reason=f"licensed JIGSAWS meta files not found in {REAL_DIR}")

# Invented rows (not JIGSAWS data) in the release layout: name, '', skill, GRS, '', six elements.
GOOD = ["Knot_Tying_B001\t\tN\t15\t\t2\t3\t2\t3\t2\t3",
        "Knot_Tying_C001\t\tI\t20\t\t3\t3\t3\t4\t3\t4",
        "Knot_Tying_D001\t\tE\t24\t\t4\t4\t3\t4\t4\t5"]


def write(tmp_path, lines, name="meta_file_Knot_Tying.txt", newline="\r\n", trailing="\r\n"):
    path = tmp_path / name
    path.write_bytes((newline.join(lines) + newline + trailing).encode())
    return path


# --- loader ---

def test_load_meta_file_columns_and_values(tmp_path):
    df = J.load_meta_file(write(tmp_path, GOOD))
    assert tuple(df.columns) == J.COLUMNS
    assert df["trial"].tolist() == ["Knot_Tying_B001", "Knot_Tying_C001", "Knot_Tying_D001"]
    second = df.loc[1, ["task", "surgeon", "trial_no", "skill", "grs_total"]].tolist()
    assert second == ["Knot_Tying", "C", 1, "I", 20]
    assert df.loc[2, list(J.CRITERIA)].tolist() == [4, 4, 3, 4, 4, 5]
    assert (df[list(J.CRITERIA)].sum(axis=1) == df["grs_total"]).all()
    assert df.attrs["synthetic"] is False


@pytest.mark.parametrize("newline,trailing,sep", [("\r\n", "\r\n", None), ("\n", "\n", None),
                                                  ("\n", "", None), ("\r\n", "\r\n\r\n", " "),
                                                  ("\n", "", "   ")])
def test_line_endings_separators_and_blank_lines(tmp_path, newline, trailing, sep):
    lines = GOOD if sep is None else [" ".join(line.split()).replace(" ", sep) for line in GOOD]
    got = J.load_meta_file(write(tmp_path, [lines[0], "", *lines[1:]], newline=newline, trailing=trailing))
    pd.testing.assert_frame_equal(got, J.load_meta_file(write(tmp_path, GOOD, name="ref.txt")))


@pytest.mark.parametrize("bad_line,reason", [
    ("Knot_Tying_C001\t\tI\t17\t\t3\t3\t3\t4\t4", "wrong field count"),
    ("Knot_Tying_C001\t\tI\t20\t\t3\t3\t3\t4\t3\t4\t1", "wrong field count"),
    ("Knot_Tying_C001\t\tI\t20\t\t3\t3\t3.0\t4\t3\t4", "TM '3.0' is not an integer"),
    ("Knot_Tying_C001\t\tI\ttwenty\t\t3\t3\t3\t4\t3\t4", "GRS total 'twenty' is not an integer"),
    ("Knot_Tying_C001\t\tI\t22\t\t3\t3\t3\t4\t3\t6", "Q = 6 is outside the Likert range 1-5"),
    ("Knot_Tying_C001\t\tI\t16\t\t0\t3\t3\t4\t3\t3", "TR = 0 is outside the Likert range"),
    ("Knot_Tying_C001\t\tX\t20\t\t3\t3\t3\t4\t3\t4", "unknown skill letter 'X'"),
    ("Knot_Tying_B001\t\tN\t20\t\t3\t3\t3\t4\t3\t4",
     "duplicated trial 'Knot_Tying_B001' \\(first on line 1\\)"),
    ("Knot_Tying_C001\t\tI\t21\t\t3\t3\t3\t4\t3\t4", "GRS total 21 != 20"),
    ("KnotTying-C001\t\tI\t20\t\t3\t3\t3\t4\t3\t4", "trial name 'KnotTying-C001'"),
])
def test_malformed_line_names_file_and_line(tmp_path, bad_line, reason):
    path = write(tmp_path, [GOOD[0], bad_line, GOOD[2]])
    with pytest.raises(ValueError, match=f"meta_file_Knot_Tying.txt: line 2: {reason}"):
        J.load_meta_file(path)


@pytest.mark.parametrize("content", [b"", b"\r\n\r\n", b"# only a comment\r\n"])
def test_file_without_rows_is_an_error(tmp_path, content):
    path = tmp_path / "meta_file_Suturing.txt"
    path.write_bytes(content)
    with pytest.raises(ValueError, match="meta_file_Suturing.txt: no data rows"):
        J.load_meta_file(path)


def test_non_utf8_file_is_an_error(tmp_path):
    path = tmp_path / "meta_file_Suturing.txt"
    path.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(ValueError, match="not a UTF-8 text file"):
        J.load_meta_file(path)


likert_tables = st.lists(
    st.tuples(st.sampled_from("BCDEFGHI"), st.integers(1, 5), st.sampled_from("EIN"),
              st.lists(st.integers(1, 5), min_size=6, max_size=6)),
    min_size=1, max_size=20, unique_by=lambda r: (r[0], r[1]))


@settings(max_examples=40, deadline=None)
@given(likert_tables, st.sampled_from(J.TASKS))
def test_format_then_load_round_trips(rows, task):
    df = pd.DataFrame([{"trial": f"{task}_{s}{k:03d}", "skill": lvl, "grs_total": sum(sc),
                        **dict(zip(J.CRITERIA, sc))} for s, k, lvl, sc in rows])
    text = J.format_meta_file(df, header="SYNTHETIC test")
    assert text.endswith("\r\n\r\n") and all(line.count("\t") == 10 for line in text.split("\r\n")[1:-2])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "meta.txt"
        path.write_bytes(text.encode())
        got = J.load_meta_file(path)
    assert got.attrs["synthetic"] is True
    assert got["trial"].tolist() == df["trial"].tolist()
    assert got[["skill", "grs_total", *J.CRITERIA]].to_dict("records") == \
        df[["skill", "grs_total", *J.CRITERIA]].to_dict("records")


def test_write_meta_file_refuses_to_overwrite(tmp_path):
    df = J.load_meta_file(write(tmp_path, GOOD))
    path = J.write_meta_file(df, tmp_path / "out" / "meta_file_Knot_Tying.txt")
    with pytest.raises(FileExistsError, match="exists; pass overwrite=True"):
        J.write_meta_file(df, path)
    J.write_meta_file(df, path, overwrite=True)
    pd.testing.assert_frame_equal(J.load_meta_file(path), df)


# --- release layout and data source ---

def make_release(root, nested=True, tasks=J.TASKS, synthetic=False):
    for task in tasks:
        lines = [line.replace("Knot_Tying", task) for line in GOOD]
        folder = root / task if nested else root
        folder.mkdir(parents=True, exist_ok=True)
        write(folder, lines, name=f"{J.SYNTHETIC_PREFIX if synthetic else ''}meta_file_{task}.txt")
    return root


@pytest.mark.parametrize("nested", [True, False])
def test_find_meta_files_and_load_task_in_both_layouts(tmp_path, nested):
    make_release(tmp_path, nested)
    files = J.find_meta_files(tmp_path)
    assert set(files) == set(J.TASKS)
    assert J.find_meta_files(tmp_path, synthetic=True) == {}
    df = J.load_task(tmp_path, "Needle_Passing", allow_subset=True)  # a toy release of 3 trials per task
    assert (df["task"] == "Needle_Passing").all() and len(df) == 3


def test_load_task_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown task 'Knot_tying'"):
        J.load_task(tmp_path, "Knot_tying")
    with pytest.raises(ValueError, match="no ratings file for Suturing: tried"):
        J.load_task(tmp_path, "Suturing")
    write(tmp_path, GOOD, name="meta_file_Suturing.txt")  # Knot_Tying rows in the Suturing file
    with pytest.raises(ValueError, match="trials of another task in the Suturing file"):
        J.load_task(tmp_path, "Suturing")


def test_data_source_order(tmp_path):
    env_dir, repo = make_release(tmp_path / "env"), tmp_path / "repo"
    make_release(repo, nested=False, synthetic=True)
    src = J.data_source({"JIGSAWS_DIR": str(env_dir)}, repo_dir=repo)
    assert (src.kind, src.root, src.synthetic) == ("JIGSAWS_DIR", env_dir, False)
    src = J.data_source({}, repo_dir=repo)
    assert src.synthetic and "SYNTHETIC SAMPLE - NOT THE REAL JIGSAWS" in src.banner()
    assert len(src.load("Suturing")) == 3
    make_release(repo, nested=True)
    src = J.data_source({}, repo_dir=repo, allow_subset=True)
    assert src.kind == "repository" and "REAL JIGSAWS ratings (found via repository) - SUBSET" in src.banner()


def test_data_source_errors(tmp_path):
    make_release(tmp_path / "partial", tasks=["Suturing"])
    missing = r"lacks meta_file_<Task>.txt for \['Knot_Tying', 'Needle_Passing'\]"
    with pytest.raises(ValueError, match=missing):
        J.data_source({"JIGSAWS_DIR": str(tmp_path / "partial")}, repo_dir=tmp_path)
    with pytest.raises(ValueError, match="holds real meta files for \\['Suturing'\\] only"):
        J.data_source({}, repo_dir=tmp_path / "partial")
    with pytest.raises(ValueError, match="no JIGSAWS ratings: set JIGSAWS_DIR"):
        J.data_source({}, repo_dir=tmp_path / "nothing")


# --- the committed synthetic sample ---

@pytest.mark.parametrize("task", J.TASKS)
def test_synthetic_sample(task):
    path = J.REPO_DATA / f"SYNTHETIC_meta_file_{task}.txt"
    raw = path.read_bytes()
    assert raw.startswith(b"# SYNTHETIC sample") and raw.endswith(b"\r\n\r\n")
    assert all(line.count(b"\t") == 10 for line in raw.split(b"\r\n")[1:-2])
    df = J.load_task(J.REPO_DATA, task, synthetic=True)
    assert df.attrs["synthetic"] is True and len(df) == SYNTHETIC_TRIALS[task]
    assert set(df["skill"]) == set(J.SKILLS)


def test_synthetic_sample_regenerates_identically_and_refuses_overwrite(tmp_path):
    script = J.REPO_DATA / "make_synthetic.py"
    run = [sys.executable, str(script), "--out", str(tmp_path)]
    subprocess.run(run, check=True, capture_output=True)
    for task in J.TASKS:
        name = f"SYNTHETIC_meta_file_{task}.txt"
        assert (tmp_path / name).read_bytes() == (J.REPO_DATA / name).read_bytes()
    again = subprocess.run(run, capture_output=True, text=True)
    assert again.returncode != 0 and "--force" in again.stderr
    subprocess.run([*run, "--force"], check=True, capture_output=True)


# --- analysis helpers ---

def likert(m, seed):
    return pd.DataFrame(np.random.default_rng(seed).integers(1, 6, size=(m, 6)), columns=list(J.CRITERIA))


def test_level_groups_mean_table_and_graphs():
    df = J.load_task(J.REPO_DATA, "Suturing", synthetic=True)
    means = A.mean_table(df)
    assert list(means.index) == list(A.GROUPS) and means.loc["all", "n"] == len(df)
    for level in J.SKILLS:
        rows = df[df["skill"] == level]
        np.testing.assert_allclose(means.loc[level, list(J.CRITERIA)], rows[list(J.CRITERIA)].mean())
    graphs = A.level_graphs(df)
    expert = learn_graph(df[df["skill"] == "E"][list(J.CRITERIA)])
    np.testing.assert_allclose(graphs["E"].adjacency, expert.adjacency)
    with pytest.raises(ValueError, match="no trials of skill level 'I'"):
        A.level_groups(df[df["skill"] != "I"])


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.integers(0, 10_000))
def test_eps_at_most_one_vote_equals_eps_zero_and_graphs_shrink_with_eps(m, seed):
    """The notebook's eps argument: integer ratings give the graph of the mean order at any eps <= 1/m,
    and on eps in [0, 1] the edge sets are nested."""
    Z = likert(m, seed)
    g0 = learn_graph(Z, 0.0)
    means = Z.mean().to_numpy()
    np.testing.assert_allclose(g0.adjacency, np.maximum(means[:, None] - means[None, :], 0.0), atol=1e-12)
    assert learn_graph(Z, 1.0 / m).edge_set() == g0.edge_set()
    previous = g0.edge_set()
    for eps in np.linspace(0.0, 1.0, 11):
        edges = learn_graph(Z, eps).edge_set()
        assert edges <= previous
        previous = edges
    counts = A.eps_sensitivity(Z, [0.0, 0.5, 1.0])
    assert counts.tolist() == [len(learn_graph(Z, e).edges()) for e in (0.0, 0.5, 1.0)]


def test_edge_counts_over_the_notebooks_eps_grid_equal_those_of_learn_graph():
    """`eps_sensitivity` and `matched_over_eps` skip building the graphs; on the notebook's whole grid their counts
    are those of `learn_graph`'s graphs."""
    df = J.load_task(ROOT / "data" / "jigsaws_ratings", "Knot_Tying", synthetic=True)
    for rows in A.level_groups(df).values():
        Z = rows[list(J.CRITERIA)]
        counts = A.eps_sensitivity(Z, A.EPS_SWEEP)
        assert counts.tolist() == [len(learn_graph(Z, e).edges()) for e in A.EPS_SWEEP]
        assert len(set(counts.tolist())) > 3  # the grid spans graphs of different sizes
    matched = A.matched_over_eps(df, paper_edges(), A.EPS_SWEEP)
    assert matched.tolist() == [A.comparison_table(A.level_graphs(df, e), paper_edges()).loc["total", "matched"]
                                for e in A.EPS_SWEEP]
    assert len(set(matched.tolist())) > 3


def test_bootstrap_summaries():
    Z = likert(15, 5)
    g = learn_graph(Z)
    boot = bootstrap_edges(Z, n_resamples=200, seed=2).present
    s = A.bootstrap_summary(boot, g)
    freq = boot.mean(axis=0)[g.adjacency > 0]
    assert s["edges"] == len(g.edges()) and s["freq>=0.95"] == (freq >= 0.95).sum()
    assert s["min_edge_freq"] == pytest.approx(freq.min())
    assert 0.0 <= s["same_graph"] <= s["min_edge_freq"]
    table = A.edge_frequency_table(g, boot)
    assert len(table) == len(g.edges()) and table["freq"].is_monotonic_increasing
    present = A.edges_present(boot, g.specs, g.edge_set())
    assert present.tolist() == (boot & (g.adjacency > 0)).sum(axis=(1, 2)).tolist()
    fd = A.frequency_digraph(g, boot)
    assert set(fd.edges()) == g.edge_set()


def test_vote_graph_hasse_and_extremes():
    specs = list(J.CRITERIA)
    graphs = [learn_graph(pd.DataFrame([row], columns=specs)) for row in
              ([5, 4, 3, 2, 1, 1], [4, 5, 3, 2, 1, 1], [5, 4, 2, 3, 1, 1])]
    vote = A.vote_graph(graphs)
    assert ("TR", "SNH") in vote.edge_set() and ("TM", "FO") in vote.edge_set()
    assert ("P", "Q") not in vote.edge_set() and ("Q", "P") not in vote.edge_set()
    g = learn_graph(likert(10, 8))
    h = A.hasse_diagram(g)
    np.testing.assert_array_equal(h.weights, g.weights)
    closure = nx.transitive_closure_dag
    assert set(closure(h.to_networkx()).edges()) == set(closure(g.to_networkx()).edges())
    roots, sinks = A.extremes(learn_graph(pd.DataFrame([[5, 4, 3, 2, 1, 1]], columns=specs)))
    assert roots == ["TR"] and sinks == ["P", "Q"]
    with pytest.raises(ValueError, match="same specs"):
        A.vote_graph([graphs[0], learn_graph([[1, 2, 3, 4, 5, 6]], check_scales=False)])


# --- the paper's figure as transcribed in notebook 05 ---

def paper_edges():
    """The single transcription of the paper's figure (`peg_utils.paper`), which the notebook reads."""
    from peg_utils import paper

    return paper.JIGSAWS_KNOT_EDGES.value


def test_paper_transcription_has_58_edges_in_four_dags():
    edges = paper_edges()
    assert {g: len(set(e)) for g, e in edges.items()} == {"E": 15, "I": 15, "N": 14, "all": 14}
    assert sum(len(e) for e in edges.values()) == 58
    for e in edges.values():
        assert len(set(e)) == len(e)
        graph = nx.DiGraph(e)
        assert set(graph.nodes) == set(J.CRITERIA) and nx.is_directed_acyclic_graph(graph)
        assert dag_weights(nx.to_numpy_array(graph, nodelist=J.CRITERIA)).max() == 6


# --- real data (licensed; never copied into the repository) ---

@real
def test_real_files_trial_counts():
    counts = {t: len(J.load_task(REAL_DIR, t)) for t in J.TASKS}
    assert counts == {"Knot_Tying": 36, "Needle_Passing": 28, "Suturing": 39}
    src = J.data_source({"JIGSAWS_DIR": str(REAL_DIR)})
    assert src.kind == "JIGSAWS_DIR" and not src.load("Suturing").attrs["synthetic"]
    knot = src.load("Knot_Tying")
    assert knot["skill"].value_counts().to_dict() == {"N": 16, "E": 10, "I": 10}


@real
def test_real_knot_tying_graphs_agree_with_the_paper():
    """Our target: at the notebook's eps, >= 56 of the paper figure's 58 edges (we get 57: one reversed, one extra)."""
    graphs = A.level_graphs(J.load_task(REAL_DIR, "Knot_Tying"), A.EPS)
    table = A.comparison_table(graphs, paper_edges())
    assert table.loc["total", "reference_edges"] == 58
    assert table.loc["total", "matched"] >= 56
    assert compare_edges(graphs["E"], paper_edges()["E"])["reversed_list"] == [("SNH", "TR")]
    assert compare_edges(graphs["all"], paper_edges()["all"])["extra_list"] == [("TR", "P")]


def test_reproduce_without_the_licensed_files_leaves_the_committed_real_data_results(tmp_path):
    """`make reproduce NOTEBOOK=05` on a machine without the JIGSAWS release: the run goes to
    results/_synthetic/, its rows are marked simulated, and the committed notebook, metrics and
    figures stay byte-identical."""
    import os
    import shutil

    repo = tmp_path / "repo"
    shutil.copytree(ROOT / "peg_utils", repo / "peg_utils", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "data" / "jigsaws_ratings", repo / "data" / "jigsaws_ratings")
    shutil.copy(ROOT / "requirements.in", repo / "requirements.in")  # environment.json lists its packages
    (repo / "notebooks").mkdir()
    shutil.copy(NOTEBOOK, repo / "notebooks" / NOTEBOOK.name)
    shutil.copytree(ROOT / "results" / "05_jigsaws", repo / "results" / "05_jigsaws")
    shutil.copytree(ROOT / "results" / "figures", repo / "results" / "figures")
    shutil.copy(ROOT / "results" / "environment.json", repo / "results" / "environment.json")  # the machine record
    committed = {p: p.read_bytes() for p in [*(repo / "results").rglob("*"), repo / "notebooks" / NOTEBOOK.name]
                 if p.is_file()}
    env = {k: v for k, v in os.environ.items() if k not in ("JIGSAWS_DIR", "PEG_RESULTS_DIR", "PEG_RESULTS_VARIANT")}
    env.update(PEG_BUDGET="full", PYTHONPATH=str(repo), MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "peg_utils.repro", "run", f"notebooks/{NOTEBOOK.name}"],
                          cwd=repo, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "SYNTHETIC sample" in proc.stdout and "_synthetic" in proc.stdout
    for path, data in committed.items():
        assert path.read_bytes() == data, f"{path} was changed"
    synthetic = repo / "results" / "_synthetic"
    doc = json.loads((synthetic / "05_jigsaws" / "metrics.json").read_text())
    assert doc["rows"] and all(r["kind"] == "simulated" for r in doc["rows"])
    assert (synthetic / "notebooks" / NOTEBOOK.name).exists() and list((synthetic / "figures").glob("05_*.png"))
    assert json.loads((synthetic / "environment.json").read_text())["cores"] >= 1  # its own machine record
    assert not list((repo / "results").glob("_staging-*"))


def test_a_real_file_with_another_trial_count_than_the_release_is_refused_unless_asked(tmp_path):
    """A file cut at a line boundary parses cleanly: only the release's trial count can tell."""
    for task in J.TASKS:
        df = J.load_task(ROOT / "data" / "jigsaws_ratings", task, synthetic=True)
        J.write_meta_file(df.iloc[:30], tmp_path / f"meta_file_{task}.txt")  # written as a release file
    source = J.data_source({"JIGSAWS_DIR": str(tmp_path)})
    with pytest.raises(ValueError, match="30 trials, the JIGSAWS release has 36 for Knot_Tying"):
        source.load("Knot_Tying")
    subset = J.data_source({"JIGSAWS_DIR": str(tmp_path)}, allow_subset=True)
    assert len(subset.load("Knot_Tying")) == 30
    banner = subset.banner()
    assert "SUBSET of the release" in banner and "30 trials of the release's 39" in banner


@real
def test_the_real_release_has_the_release_counts():
    assert {t: len(J.load_task(REAL_DIR, t)) for t in J.TASKS} == J.RELEASE_TRIALS


def test_a_count_is_read_as_fragile_below_half_of_the_resamples_and_the_sweep_spans_0_to_1():
    assert A.fragility_text(0.49).startswith("most resamples reproduce fewer")
    assert A.fragility_text(A.FRAGILE_BELOW) == A.fragility_text(0.9) == "at least half reproduce as many. "
    assert A.EPS_SWEEP[0] == 0.0 and A.EPS_SWEEP[-1] == 1.0 and len(A.EPS_SWEEP) == round(1 / A.EPS_STEP) + 1
    assert np.allclose(np.diff(A.EPS_SWEEP), A.EPS_STEP)


def test_decisions_record_the_bootstrap_seed_and_every_threshold():
    cfg = A.config("full")
    assert A.decisions(cfg) == {"seeds": {"bootstrap": cfg.seed},
                                "thresholds": {"eps": cfg.eps, "fragile_below": A.FRAGILE_BELOW,
                                               "stable_frequencies": [0.95, 0.80]}}
