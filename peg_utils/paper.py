"""The paper's numbers, each typed once, with where in the paper it stands.

Puranic, Deshmukh, Nikolaidis, *Learning Performance Graphs from Demonstrations via Task-Based
Evaluations* (RA-L 2023; "Sec." is the main text, "App." its appendix). Experiments, claims and tests
import these names; a number the paper gives is never typed anywhere else. Each entry says what it
is and where it comes from (section and figure, table or paragraph), in our words.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperValue:
    """A number of the paper: its value, what it measures and where it stands."""

    value: object
    what: str
    where: str


def _v(value, what: str, where: str) -> PaperValue:
    return PaperValue(value, what, where)


# ---- Sec. 4.1, comparison with the LfD-STL baseline (grid world, 2D car) -----------------------

GRID_SUCCESS = {
    "peglearn": _v(0.80, "grid world, p = 0.2: success rate of Double Q on PeGLearn's rewards", "App. Discrete-World"),
    "manual": _v(0.81, "grid world, p = 0.2: success rate on the user DAG's rewards", "App. Discrete-World"),
}
GRID_OVERHEAD_SECONDS = _v(2.0, "PeGLearn adds at most this many seconds to LfD-STL's reward inference",
                           "App. Discrete-World")
GRID_GAMMA = _v(0.8, "Double Q-learning's discount in the grid world", "App. Discrete-World")
GRID_ALPHA = _v(0.1, "Double Q-learning's learning rate in the grid world", "App. Discrete-World")
DEMONSTRATIONS_BASELINE = _v(8, "demonstrations of the grid world and 2D car comparisons (m)",
                             "Sec. 4.1, first paragraph")
FEWER_DEMOS_THAN_IRL = _v(4, "PeGLearn needs at least this many times fewer demonstrations than IRL", "Sec. 4.1")
CAR2D_REWARD_SECONDS = _v(30.0, "reward inference time of either DAG (upper bound)", "Sec. 4.1, 2D driving results")
CAR2D_EDGES = _v((("phi1", "phi2"), ("phi1", "phi3"), ("phi1", "phi4"), ("phi2", "phi4"), ("phi3", "phi4")),
                 "the 2D car's learned DAG (edge u -> v: u ranks above v)", "Sec. 4.1, Fig. 2D driving (a)")

# ---- Sec. 4.2, MiR100 navigation ---------------------------------------------------------------

MIR_SUCCESS = {
    "PPO_expert": _v(0.81, "PPO on the expert reward: success over 100 trials", "Sec. 4.2, results paragraph"),
    "PPO_peglearn": _v(0.79, "PPO on PeGLearn's reward: success over 100 trials", "Sec. 4.2, results paragraph"),
    "TD3_expert": _v(0.93, "D4PG on the expert reward (TD3 here): success", "Sec. 4.2, results paragraph"),
    "TD3_peglearn": _v(0.90, "D4PG on PeGLearn's reward (TD3 here): success", "Sec. 4.2, results paragraph"),
}
MIR_DEMO_SUCCESS = _v(0.50, "successful demonstrations: 15 of 30", "Sec. 4.2, demonstrations paragraph")
MIR_DEMONSTRATIONS = _v(30, "demonstrations, half of them failures", "Sec. 4.2")
MIR_REWARD_SECONDS = _v(30.0, "PeGLearn extracted the rewards within this many seconds (upper bound)",
                        "App. MiR100 Navigation Experiment")
MIR_TRAINING_STEPS = _v(3_000_000, "env steps of each PPO training session (D4PG's ran 'under similar training "
                        "conditions')", "App. MiR100 Navigation Experiment")
MIR_REWARD_HIDDEN = _v((512, 512), "the reward network: two hidden layers of 512 nodes", "Sec. 4.2")
MIR_D4PG = {
    "actors": _v(5, "D4PG's parallel actors", "App. MiR100, table of D4PG hyperparameters"),
    "mlp": _v((256, 256), "D4PG's actor and critic hidden layers", "App. MiR100, table of D4PG hyperparameters"),
    "n_step": _v(5, "D4PG's n-step returns", "App. MiR100, table of D4PG hyperparameters"),
    "exploration_noise": _v(0.3, "D4PG's exploration noise", "App. MiR100, table of D4PG hyperparameters"),
    "gamma": _v(0.99, "D4PG's discount factor", "App. MiR100, table of D4PG hyperparameters"),
    "batch_size": _v(256, "D4PG's mini-batch size", "App. MiR100, table of D4PG hyperparameters"),
    "learning_rate": _v(5e-4, "D4PG's actor and critic learning rates", "App. MiR100, table of D4PG hyperparameters"),
}

# ---- Sec. 4.3, CARLA driving and the AMT user study --------------------------------------------

DRIVING_EDGES = _v({1: [("phi2", "phi1"), ("phi3", "phi1"), ("phi2", "phi3")],
                    2: [("phi2", "phi1"), ("phi3", "phi1"), ("phi3", "phi2")],
                    3: []},
                   "the learned graph of each batch of driving videos", "App. CARLA-AMT Survey, DAG figure")
DRIVING_LANE_WIDTH = _v(3.66, "width of a US highway lane (12 ft), m", "App. CARLA-AMT Survey, phi_1")
DRIVING_LANE_TOLERANCE = _v(0.3, "phi_1's tolerance delta on the distance to the lane centre (1 ft), m",
                            "App. CARLA-AMT Survey, phi_1")
DRIVING_SPEED_LIMIT_MPH = _v(65, "phi_2's speed limit v_max (v_min = 0), mph", "App. CARLA-AMT Survey, phi_2")
DRIVING_SAFE_DISTANCE = _v(15.0, "phi_3's safe distance d_safe to a lead vehicle (Gym-CARLA's), m",
                           "App. CARLA-AMT Survey, phi_3")
SURVEY_PARTICIPANTS = _v(146, "participants kept (150 recruited)", "Sec. 4.3, User Study")
SURVEY_ANOVA = _v({"agent": {"df": 2, "F": 34.558, "p": "< .001", "partial_eta2": 0.139},
                   "batch": {"df": 2, "F": 0.172, "p": ".842", "partial_eta2": 0.001},
                   "agent:batch": {"df": 4, "F": 1.605, "p": ".172", "partial_eta2": 0.015},
                   "Residual": {"df": 429}},
                  "two-way ANOVA of the Hamming score, agent x batch", "Sec. 4.3, Analysis")
SURVEY_MEANS = _v({"PH": 0.475, "KH": 0.724, "RH": 0.660}, "marginal mean Hamming score per agent",
                  "Sec. 4.3, Analysis")
SURVEY_SE = _v(0.022, "standard error of each marginal mean", "Sec. 4.3, Analysis")
SURVEY_PAIRWISE = _v("PH vs RH p < .001, PH vs KH p < .001 (KH higher than PH)",
                     "Bonferroni-adjusted pairwise comparisons of the agents", "Sec. 4.3, Analysis")
SURVEY_DEMOGRAPHICS = _v("73 male, 72 female, 1 other; age 22-79, mean 40.67; 22.4 years of driving on average",
                         "the kept participants", "Sec. 4.3, User Study")


# ---- App. JIGSAWS -------------------------------------------------------------------------------

#: Transcribed from the TikZ source of the figure "DAGs for the Knot-Tying task" (fig:jigsaws in the
#: paper's LaTeX source), in its draw order; its node ids 1..6 are TR, SNH, TM, FO, P, Q, and an edge
#: u -> v means u was performed better than v. The Experts panel draws (4) -- (3) twice: one edge.
JIGSAWS_KNOT_EDGES = _v({
    "E": [("TR", "TM"), ("SNH", "TM"), ("SNH", "TR"), ("FO", "TM"), ("FO", "SNH"), ("FO", "TR"), ("FO", "P"),
          ("P", "TM"), ("P", "SNH"), ("P", "TR"), ("Q", "TR"), ("Q", "SNH"), ("Q", "TM"), ("Q", "FO"), ("Q", "P")],
    "I": [("TR", "P"), ("TR", "FO"), ("TR", "TM"), ("TR", "SNH"), ("SNH", "TM"), ("FO", "P"), ("FO", "TM"),
          ("FO", "SNH"), ("P", "TM"), ("P", "SNH"), ("Q", "TR"), ("Q", "SNH"), ("Q", "TM"), ("Q", "FO"), ("Q", "P")],
    "N": [("TR", "TM"), ("SNH", "TM"), ("SNH", "P"), ("SNH", "TR"), ("FO", "TM"), ("FO", "SNH"), ("FO", "TR"),
          ("FO", "P"), ("P", "TM"), ("Q", "TR"), ("Q", "SNH"), ("Q", "TM"), ("Q", "FO"), ("Q", "P")],
    "all": [("TR", "TM"), ("TR", "SNH"), ("SNH", "TM"), ("FO", "TM"), ("FO", "SNH"), ("FO", "TR"), ("FO", "P"),
            ("P", "TM"), ("P", "SNH"), ("Q", "TR"), ("Q", "SNH"), ("Q", "TM"), ("Q", "FO"), ("Q", "P")],
}, "the Knot-Tying performance graph of each expertise level and of all surgeons", "App. JIGSAWS, Fig. DAGs")

def value(entry: PaperValue | dict):
    """The bare value(s) of an entry (a dict of entries gives a dict of values)."""
    if isinstance(entry, dict):
        return {k: value(v) for k, v in entry.items()}
    return entry.value
