"""The calibration runs of docs/calibration.md: hand-coded over 3 seeds x 20 protocol repetitions.

Run: .venv/bin/python docs/calibration_runs.py
"""

import numpy as np

from wlcli.config import WorldConfig
from wlcli.experiment.collection import LearnConfig, Protocol, evaluate, learn
from wlcli.selection.registry import get_method

ROWS = [  # p_enter, p_dirt, p_ignite, p_grow
    (0.04, 0.3, 0.01, 0.15), (0.04, 0.3, 0.01, 0.2), (0.04, 0.3, 0.01, 0.25), (0.04, 0.3, 0.01, 0.3),
    (0.04, 0.5, 0.01, 0.15), (0.04, 0.5, 0.01, 0.2), (0.02, 0.5, 0.01, 0.2), (0.04, 0.3, 0.015, 0.2),
]

if __name__ == "__main__":
    method = get_method("hand-coded")
    for p_enter, p_dirt, p_ignite, p_grow in ROWS:
        world = WorldConfig(p_enter=p_enter, p_dirt=p_dirt, p_ignite=p_ignite, p_grow=p_grow)
        learnt = learn(method, np.full(8, 0.5), world, LearnConfig(), seed=1)
        scores = np.concatenate(
            [evaluate(method, learnt, world, Protocol(repeats=20), seed=s).scores.ravel() for s in (11, 12, 13)]
        )
        print(p_enter, p_dirt, p_ignite, p_grow, f"{scores.mean():.2f} se {scores.std() / np.sqrt(scores.size):.2f}")
