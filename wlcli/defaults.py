"""The learning's defaults, written once (issue 36): the house robot's `wlcli.learning.LearnConfig` and a
problem's `wlcli.problems.Problem` take theirs from here, so a problem that sets none of them learns as
the house robot does. They were measured on the house robot (docs/methods.md; the paper fixes gamma, the
nets' hidden units, their trials' length and their sweeps); a problem that needs others sets its own."""

GAMMA = 0.6
"""The discount (the paper's §3.2)."""
ALPHA = 0.05
"""Q-learning's rate [ours]."""
BETA = 0.05
"""W-learning's rate [ours]."""
Q_INIT = 0.1
"""Q tables start uniform in [0, q_init) times the agent's strength [ours]."""
W_INIT = 0.1
"""W tables start uniform in (-w_init, 0] [ours]."""
HIDDEN = 10
"""Hidden units per net (the paper's §3.2)."""
NET_LR = 0.005
"""The nets' SGD step in each replayed update [ours]."""
EPSILON = 0.5
"""Exploration while a net acts: a random action (or agent) with this chance [ours]."""
TRIAL_STEPS = 1400
"""Steps per trial of acting, remembered, then replayed (the paper's)."""
SWEEPS = 30
"""Backward replays of each trial (the paper's)."""

PROBLEM_BEFORE_ISSUE_36 = {"alpha": 0.1, "beta": 0.1, "epsilon": 0.1, "net_lr": 0.01, "trial_steps": 1000, "sweeps": 10}
"""A problem's own defaults until issue 36 gave it the house robot's. The problems whose committed tables
were made with them (Ant World, the own-problem examples) set them: `Problem(..., **PROBLEM_BEFORE_ISSUE_36)`."""
