"""An env with a vector reward as a problem (issue 36, docs/own_problem.md "A vector reward"):
MO-Gymnasium's Resource Gathering, its three objectives given to three selfish agents.

The env (MO-Gymnasium's `resource-gathering-v0`, as it ships) is a 5 x 5 grid: the robot starts at
home, a gold piece and a gem lie in two corners of the top rows, and two enemy cells beside them kill
the robot with chance 0.1 on each visit. An episode ends at home (the robot back there, with what it
carries) or at a death, after 100 steps at most. Its observation is (row, column, has gold, has gem);
its reward a vector: -1 at a death, +1 for gold brought home, +1 for the gem brought home.

Three agents, each rewarded by one objective (an int reward names it, MO-Gymnasium's convention;
no reward function written):

- *survive* senses where the robot is: objective 0 (-1 at a death);
- *gold* senses where the robot is and whether it holds the gold: objective 1;
- *gem* senses where the robot is and whether it holds the gem: objective 2.

The score of a held-out episode is the objectives' sum (`weights=None`: each weighs 1), at most 2.
Gamma 0.9 [ours]: the nearest trip for both pieces is 12 steps.

Needs the `mo` extra (`pip install "wlcli[mo]"`; `make install` has it).
Run: .venv/bin/wl compare --problem studies/own_problem/resource_gathering.py --out tables/
"""

from __future__ import annotations

import os
import warnings

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # mo_gymnasium imports pygame, which greets on stdout

import mo_gymnasium  # noqa: E402

from wlcli.defaults import PROBLEM_BEFORE_ISSUE_36
from wlcli.problems import Agent, Problem  # noqa: E402

ROW, COLUMN, GOLD, GEM = range(4)


def make_env():
    """MO-Gymnasium's env as registered (its TimeLimit of 100 steps included)."""
    with warnings.catch_warnings():  # its reward_space's Box casts float64 bounds to float32, and says so
        warnings.simplefilter("ignore", UserWarning)
        return mo_gymnasium.make("resource-gathering-v0")


PROBLEM = Problem(
    name="resource-gathering",
    make_env=make_env,
    components=(5, 5, 2, 2),
    observe=lambda obs, env: tuple(int(v) for v in obs),
    agents=(
        Agent("survive", senses=(ROW, COLUMN), reward=0),
        Agent("gold", senses=(ROW, COLUMN, GOLD), reward=1),
        Agent("gem", senses=(ROW, COLUMN, GEM), reward=2),
    ),
    gamma=0.9,
    episode_steps=100,
    # The problem interface's own defaults when this problem's tables were made, kept so that the
    # committed tables stand (a problem that sets none learns with the house robot's).
    **PROBLEM_BEFORE_ISSUE_36,
)
