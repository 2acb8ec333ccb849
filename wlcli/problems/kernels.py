"""Compiled loops of `wlcli.problems`: w-learning-full's replay of its W over the whole observation. (A
problem's nets, q's and hierarchical's switch, replay in the house robot's nets' kernels,
`wlcli.agents.nets`, written once.)"""

from __future__ import annotations

from numba import njit

from wlcli.agents import tables


@njit(cache=True)
def w_full_replay(q, q_off, n_actions, w, fx, winners, xs, ys, signals, conts, r, beta, sweeps):
    """W-learning over the whole observation (the paper's §7): `sweeps` backward passes over the
    remembered steps, each loser's W_i(x) (x the whole observation, fx[t]) moved toward what it lost
    (`tables.loss`, with the agents' tables as they ended); w is [agents, states]."""
    n = xs.shape[1]
    for _ in range(sweeps):
        for t in range(fx.shape[0] - 1, -1, -1):
            for i in range(n):
                if i != winners[t]:
                    lost = tables.loss(
                        q, 0, q_off[i] + xs[t, i] * n_actions, r[i] * signals[t, i], q_off[i] + ys[t, i] * n_actions,
                        conts[t], n_actions,
                    )  # fmt: skip
                    w[i, fx[t]] += beta * (lost - w[i, fx[t]])
