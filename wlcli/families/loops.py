"""The compiled loops that learn and exploit collections, batched over worlds.

Roles (STYLE.md): the agents own values and updates (`wlcli.agents.tables`, in the house's layout
`wlcli.agents.collection`), an arbiter turns values into one action and learns its W
(`wlcli.selection.arbiters`, the same kernels every problem calls), and these loops step the world
and own neither. World b of the batch runs collection `cid[b]` (learning: collection b).

Counters, per world (int64 unless said):
    counts[b, 0]  steps of the Q phase        counts[b, 1]  per-agent updates in it
    counts[b, 2]  steps of the W phase        counts[b, 3]  per-agent updates in it
"Per-agent updates" of a step is the most value writes any one agent made in it (the paper's
"updates per timestep (per agent)").
"""

from __future__ import annotations

from collections import namedtuple

from numba import njit

from wlcli.agents import layout
from wlcli.agents.collection import HOUSE, N_ACTIONS
from wlcli.selection import agent_hierarchy, arbiters, hand_coded, hand_coded_plus, random_policy
from wlcli.selection.registry import (
    AGENT_HIERARCHY,
    COLLECTIVE_UNHAPPINESS,
    HAND_CODED,
    HAND_CODED_PLUS,
    NEGOTIATED,
    RANDOM,
    W_LEARNING,
)
from wlcli.world import kernels as K

# The loops' arguments come in named bundles, so that a call site says what it passes; world is
# `wlcli.world.engine.Worlds` (HouseBatch.worlds), agents a `wlcli.agents.layout.Agents` (the house
# robot's `wlcli.agents.collection.HOUSE`, or a crowd's). The house robot's callers pass None for it:
# numba then compiles the loop for HOUSE as constants (its eight agents' loops unrolled, their
# offsets folded), which the house's learning runs about 12% faster for than for the same layout
# passed as arrays (`wl bench`); the arithmetic, and so every bit, is the same either way.
Phases = namedtuple("Phases", "q_steps w_steps house_steps")
"""Learning's length: steps of the Q phase, of the W phase, and steps per house."""
Rates = namedtuple("Rates", "alpha beta gamma")
"""Q-learning's rate, W-learning's rate, the discount."""
Tables = namedtuple("Tables", "q w r")
"""The collections' Q tables [C, Q entries], W tables [C, W entries] and strengths [C, agents]."""
Scratch = namedtuple("Scratch", "rng xs ys signals")
"""Per-world generator state [B] and agent states before / after and signals [B, agents]."""
Scores = namedtuple("Scores", "totals wins switches comp_hist updates trace_winner trace_action event_totals")
"""What exploiting counts per world (see `exploit_range`)."""


@K.hot
def learn_range(lo, hi, method, phases, world, lay, tables, rates, scratch, counts):
    """Worlds lo..hi-1 each learn their own collection b, of the layout `lay` (None: the house robot's,
    `HOUSE`, compiled as constants: see the module).

    Q phase (q_steps): uniform random actions (a behaviour that ignores r); every agent updates
    its Q. W phase (w_steps, W methods only): the method picks the winner from W, every agent
    keeps updating Q, and the method updates W. A new house every house_steps steps.
    Returns -1, or the world whose house could not be drawn.
    """
    q_steps, w_steps, house_steps = phases
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    q, wt, r = tables
    alpha, beta, gamma = rates
    rng, xs, ys, signals = scratch
    agents = HOUSE if lay is None else lay
    n = agents.q_off.shape[0]
    learns_w = method == W_LEARNING or method == COLLECTIVE_UNHAPPINESS
    total = q_steps + (w_steps if learns_w else 0)
    for b in range(lo, hi):
        for t in range(total):
            if t > 0 and t % house_steps == 0:
                if not K.reset_world(b, w, prm, off_dr, off_dc, off_index, dir_code, obs):
                    return b
            for i in range(n):
                xs[b, i] = layout.state(agents, i, obs, b)
            in_w_phase = t >= q_steps
            k = -1
            if not in_w_phase:
                action = K.rand_int(rng, b, K.N_ACTIONS)
            else:
                action, k, _ = arbiters.decide(
                    method, q, wt, b, agents.q_off, agents.w_off, N_ACTIONS, xs, b, agents.present, 0
                )
            K.step_world(b, action, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr)
            for i in range(n):
                ys[b, i] = layout.state(agents, i, obs, b)
                signals[b, i] = layout.signal(agents, i, events, b)
            made = arbiters.learn_step(
                method, q, wt, b, agents.q_off, agents.w_off, N_ACTIONS, xs, ys, b, k, action, r, signals, alpha, beta,
                gamma,
            )  # fmt: skip
            if not in_w_phase:
                counts[b, 0] += 1
                counts[b, 1] += made
            else:
                counts[b, 2] += 1
                counts[b, 3] += made
    return -1


@njit(cache=True, inline="always")
def exploited_step(b, t, k, prev, action, world, scores):
    """One step of an exploiting loop, counted: agent k's win, a leader switch (k unlike the step
    before's `prev`), the trace; then the world steps with `action` and its events are added up.
    Returns the step's global reward. Both families' `exploit_range` call it."""
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    if k >= 0:
        scores.wins[b, k] += 1
    if t > 0 and k != prev:
        scores.switches[b] += 1
    if t < scores.trace_winner.shape[1]:
        scores.trace_winner[b, t] = k
        scores.trace_action[b, t] = action
    reward = K.step_world(b, action, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr)
    for e in range(K.N_EVENTS):
        scores.event_totals[b, e] += events[b, e]
    return reward


@K.hot
def exploit_range(lo, hi, method, steps, world, lay, q, wt, cid, rng, xs, scores):
    """Worlds lo..hi-1 run collection cid[b] (of the layout `lay`, None for the house robot's, over its
    present agents) with no
    learning for steps[b] steps. The fixed programs (random, hand-coded, hand-coded-plus, the agent
    hierarchy) are the house robot's and read its state.

    Writes totals[b] (summed global reward), wins[b, i] (steps agent i was obeyed),
    switches[b] (steps whose winner differs from the step before), comp_hist[b, L]
    (negotiated: steps whose competition took L rounds), updates[b] (per-agent updates made).
    If trace_winner has columns, world b's first columns' worth of winners and actions are kept.
    event_totals[b, e] adds up event e over the steps (the score's breakdown).
    """
    obs = world[6]
    totals, comp_hist, updates = scores.totals, scores.comp_hist, scores.updates
    agents = HOUSE if lay is None else lay
    n, present = agents.q_off.shape[0], agents.present
    n_present = 0
    for i in range(n):
        if present[i]:
            n_present += 1
    for b in range(lo, hi):
        c = cid[b]
        prev = -2
        total = 0.0
        for t in range(steps[b]):
            for i in range(n):
                xs[b, i] = layout.state(agents, i, obs, b)
            upd = 0
            if method == RANDOM:
                action, k = random_policy.choose(rng, b)
            elif method == HAND_CODED:
                action, k = hand_coded.choose(obs, b, rng)
            elif method == HAND_CODED_PLUS:
                action, k = hand_coded_plus.choose(obs, b, rng)
            elif method == AGENT_HIERARCHY:
                action, k = agent_hierarchy.choose(q, c, xs, obs, b)
            else:  # the tabular arbiters; negotiated's first leader (one of the present) from the world's stream
                leader = arbiters.nth_present(present, K.rand_int(rng, b, n_present)) if method == NEGOTIATED else 0
                action, k, upd = arbiters.decide(
                    method, q, wt, c, agents.q_off, agents.w_off, N_ACTIONS, xs, b, present, leader
                )
                if method == NEGOTIATED:
                    comp_hist[b, upd] += 1
            updates[b] += upd
            total += exploited_step(b, t, k, prev, action, world, scores)
            prev = k
        totals[b] = total
    return -1
