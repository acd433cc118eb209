"""`make bench` runs end to end (at toy sizes) and its baseline is the literal algorithm."""

import numpy as np

from peg_utils import bench
from peg_utils.peglearn import learn_graph


def test_quick_bench_runs_every_step_and_agrees_with_the_literal_loop(capsys):
    report = bench.main(["--quick"])
    out = capsys.readouterr().out
    assert [s["n"] for s in report["speedup"]] == [16, 32]
    assert all(s["speedup"] > 0 and s["ns_per_pair"] > 0 for s in report["speedup"])
    assert report["scaling"][0]["m"] == 1_000 and report["scaling"][0]["peak_rss_mb"] > report["scaling"][0]["Z_mb"]
    assert report["mir_env_steps_per_s"] > 0 and "speed-up" in out and "wrote" not in out
    training = {r["algo"]: r for r in report["mir_training"]}
    assert set(training) == {"PPO", "TD3"} and all(r["steps_per_s"] > 0 for r in training.values())
    for r in training.values():  # the shares split the run's wall time
        assert abs(r["env_share"] + r["policy_share"] + r["update_share"] - 1) < 1e-2 and r["update_share"] > 0
    assert "PPO training:" in out and "network updates" in out and "per job alone" in out  # one after the other


def test_literal_loop_is_alg2_on_a_hand_example():
    Z = np.array([[3.0, 1.0, 2.0], [1.0, 3.0, 2.0]])
    Gp, G = bench.literal_learn_graph(Z, 0.5)
    # row 0: 0->1 (2), 0->2 (1), 2->1 (1); row 1: 1->0 (2), 1->2 (1), 2->0 (1); means / 2
    np.testing.assert_allclose(Gp, [[0, 1, 0.5], [1, 0, 0.5], [0.5, 0.5, 0]])
    np.testing.assert_allclose(G, 0.0)  # every pair cancels
    np.testing.assert_allclose(learn_graph(Z, 0.5).mean_graph, Gp)
