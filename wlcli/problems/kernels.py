"""Compiled loops of `wlcli.problems`: w-learning-full's targets, what each agent lost at every step it
remembers. (A problem's nets, q's, hierarchical's switch and w-learning-full's W, replay in the house
robot's nets' kernels, `wlcli.agents.nets`, written once.)"""

from __future__ import annotations

from numba import njit

from wlcli.agents import tables


@njit(cache=True)
def w_full_targets(q, q_off, n_actions, xs, ys, signals, conts, r, D):
    """W-learning over the whole observation (the paper's §7): D[t, i] = what agent i lost at remembered
    step t (`tables.loss`, with the agents' tables as they ended), the targets its W net replays toward."""
    for t in range(xs.shape[0]):
        for i in range(xs.shape[1]):
            D[t, i] = tables.loss(
                q, 0, q_off[i] + xs[t, i] * n_actions, r[i] * signals[t, i], q_off[i] + ys[t, i] * n_actions,
                conts[t], n_actions,
            )  # fmt: skip
