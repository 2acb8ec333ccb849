"""The arbiters over a collection of agents, for any layout: each method's choice and its W updates,
written once (docs/layers.md).

Every problem calls these: the house robot's compiled loops (`wlcli.families.loops`), a problem's
Python loop (`wlcli.problems.core`), the crowd (`wlcli.experiment.crowd`) and the ecosystem
(`wlcli.experiment.ecosystem`). A layout is given as arguments, not module constants:

    q[C, .]          the collections' Q tables, agent i's Q_i(x, a) at q_off[i] + x * n_actions + a
    wt[C, .]         their W tables, agent i's W_i(x) at w_off[i] + x
    xs[B, n]         each world's agents' subspace states (world b's at row b)
    present[n]       the agents taking part (an ecosystem's newcomer, a crowd's subset)
    r[C, n]          the strengths; signals[B, n] each agent's reward condition in the last step

A random draw is the caller's (its generator, its stream): Negotiated W-learning's first leader
comes in as `leader`, an agent index among the present.
"""

from __future__ import annotations

from numba import njit

from wlcli.agents import tables
from wlcli.selection.registry import COLLECTIVE_HAPPINESS, COLLECTIVE_UNHAPPINESS, NEGOTIATED, W_LEARNING, WQ


@njit(cache=True, inline="always")
def nth_present(present, j):
    """The j-th present agent (0-based, in index order), or -1."""
    for i in range(present.shape[0]):
        if present[i]:
            if j == 0:
                return i
            j -= 1
    return -1


@njit(cache=True, inline="always")
def w_winner(wt, c, w_off, xs, b, present, lowest):
    """The present agent with the highest W_i(x_i) (W-learning, §5), or the lowest when `lowest`
    (Minimize Collective Unhappiness, §10); ties: the lowest index."""
    k = -1
    top = 0.0
    for i in range(present.shape[0]):
        if present[i]:
            v = wt[c, w_off[i] + xs[b, i]]
            if k < 0 or ((v < top) if lowest else (v > top)):
                top = v
                k = i
    return k


@njit(cache=True, inline="always")
def wq(q, c, q_off, n_actions, xs, b, present):
    """W = Q (§9): the present agent whose best Q value is highest is obeyed; ties: the lowest index.
    (action, winner, its W)."""
    k = -1
    a_k = 0
    top = 0.0
    for i in range(present.shape[0]):
        if present[i]:
            a, v = tables.best(q, c, q_off[i] + xs[b, i] * n_actions, n_actions)
            if k < 0 or v > top:
                top = v
                k = i
                a_k = a
    return a_k, k, top


@njit(cache=True, inline="always")
def negotiate(q, c, q_off, n_actions, xs, b, present, leader):
    """Negotiated W-learning's instant competition (§8) from the first leader `leader` (W 0): every
    other present agent bids what it would lose by the leader's action (`tables.bid`); while the
    highest bid beats the leader's W, its bidder leads with that W. Nothing is stored between steps.
    (action, final leader, its W, rounds): rounds is the competition's length, 1 to n + 1."""
    k = leader
    w_k = 0.0
    a_k, _ = tables.best(q, c, q_off[k] + xs[b, k] * n_actions, n_actions)
    rounds = 0
    while True:
        rounds += 1
        top = 0.0
        top_i = -1
        for i in range(present.shape[0]):
            if i == k or not present[i]:
                continue
            w_i = tables.bid(q, c, q_off[i] + xs[b, i] * n_actions, a_k, n_actions)
            if top_i < 0 or w_i > top:
                top = w_i
                top_i = i
        if top_i >= 0 and top > w_k:
            k = top_i
            w_k = top
            a_k, _ = tables.best(q, c, q_off[k] + xs[b, k] * n_actions, n_actions)
        else:
            return a_k, k, w_k, rounds


@njit(cache=True, inline="always")
def happiness(q, c, q_off, n_actions, xs, b, present):
    """Maximize Collective Happiness (§10): the action with the highest sum of the present agents'
    Q_i(x_i, a) (ties: the lowest action). (action, winner): the winner named is the first present
    agent whose own preferred action it is, else -1 (a compromise nobody asked for)."""
    best_a = 0
    best_sum = 0.0
    for a in range(n_actions):
        total = 0.0
        for i in range(present.shape[0]):
            if present[i]:
                total += q[c, q_off[i] + xs[b, i] * n_actions + a]
        if a == 0 or total > best_sum:
            best_sum = total
            best_a = a
    for i in range(present.shape[0]):
        if present[i]:
            a_i, _ = tables.best(q, c, q_off[i] + xs[b, i] * n_actions, n_actions)
            if a_i == best_a:
                return best_a, i
    return best_a, -1


@njit(cache=True, inline="always")
def decide(method, q, wt, c, q_off, w_off, n_actions, xs, b, present, leader):
    """The action a tabular arbiter takes, exploiting: (action, obeyed agent or -1, rounds), rounds
    the per-agent updates of the choice (negotiated's competition length, W=Q's 1, else 0).
    `leader` is read by negotiated only."""
    if method == NEGOTIATED:
        a, k, _, rounds = negotiate(q, c, q_off, n_actions, xs, b, present, leader)
        return a, k, rounds
    if method == WQ:
        a, k, _ = wq(q, c, q_off, n_actions, xs, b, present)
        return a, k, 1
    if method == COLLECTIVE_HAPPINESS:
        a, k = happiness(q, c, q_off, n_actions, xs, b, present)
        return a, k, 0
    k = w_winner(wt, c, w_off, xs, b, present, method == COLLECTIVE_UNHAPPINESS)
    a, _ = tables.best(q, c, q_off[k] + xs[b, k] * n_actions, n_actions)
    return a, k, 0


@njit(cache=True, inline="always")
def _loss(q, c, q_off, n_actions, xs, ys, b, i, r, signals, gamma):
    return tables.loss(
        q,
        c,
        q_off[i] + xs[b, i] * n_actions,
        r[c, i] * signals[b, i],
        q_off[i] + ys[b, i] * n_actions,
        gamma,
        n_actions,
    )


@njit(cache=True, inline="always")
def learn_step(method, q, wt, c, q_off, w_off, n_actions, xs, ys, b, k, action, r, signals, alpha, beta, gamma):
    """What one step teaches a collection, after agent k (or -1: nobody, a random action) was obeyed
    with `action` and the world moved from xs[b] to ys[b]:

    - W first, reading Q as it stood when x was seen: W-learning (§5) moves every other agent's
      W_i(x_i) toward what it lost (`tables.loss`); Minimize Collective Unhappiness (§10) moves the
      winner's W_k(x_k) toward the others' summed loss. Other methods learn no W.
    - then every agent's one-step Q update from its own reward r_i s_i, whoever was obeyed.

    Returns the step's per-agent updates (the paper's measure): 1 for the Q updates; W-learning's
    loser writes its W too (2, where there is a loser); Collective Unhappiness's winner's W takes
    n - 1 additions (1 + n - 1). A problem whose episode ended passes gamma 0."""
    n = xs.shape[1]
    made = 1
    if k >= 0 and method == W_LEARNING:
        for i in range(n):
            if i != k:
                j = w_off[i] + xs[b, i]
                wt[c, j] += beta * (_loss(q, c, q_off, n_actions, xs, ys, b, i, r, signals, gamma) - wt[c, j])
                made = 2
    elif k >= 0 and method == COLLECTIVE_UNHAPPINESS:
        total = 0.0
        for i in range(n):
            if i != k:
                total += _loss(q, c, q_off, n_actions, xs, ys, b, i, r, signals, gamma)
                made += 1
        j = w_off[k] + xs[b, k]
        wt[c, j] += beta * (total - wt[c, j])
    for i in range(n):
        tables.update(
            q, c, q_off[i] + xs[b, i] * n_actions, action, r[c, i] * signals[b, i], q_off[i] + ys[b, i] * n_actions,
            alpha, gamma, n_actions,
        )  # fmt: skip
    return made
