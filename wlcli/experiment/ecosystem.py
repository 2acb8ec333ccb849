"""The ecosystem mind (issue 24, experiment 4; the paper's §12.2): agents that arrive and leave while
the animat runs, with nothing re-learnt.

    rec = ecosystem_probe(plan, newcomer=7)   # A_f arrives at a third of each house, leaves at two

A collection is learnt once (the plan's method and strengths, at its seed). Then each house runs it
with no learning for `steps` steps; agent `newcomer` is absent before `arrive` and after `leave`
and present between, and the other seven (the residents) are present throughout. An absent agent
makes no bid at all: W=Q's maximum and negotiated W-learning's competition run over the present
agents only (negotiated's first leader is a uniform one of them). No table is written, so an
arrival or a departure changes the dynamics at once and leaves every agent's values as they were.

Two measurements ([ours], docs/further.md):

- **The score's response over time**: the global reward per 100 steps in windows of `window` steps,
  averaged over houses; and the score before the arrival, while the newcomer is present, and after
  it leaves.
- **Invasion**: in every step while the newcomer is present, the same state's competition is also
  run without it (the residents alone, from the same random draw). The state is *contested* when
  the newcomer's own best action differs from the action the residents alone would take. There the
  probe keeps the residents' best bid with the newcomer and without it, and whether the newcomer won.
  A bid is agent i's W when the competition ends: W=Q's W_i = Q_i(x, a_i), whoever else bids;
  negotiated's W_i = Q_i(x, a_i) - Q_i(x, a_k) against the final leader k's action (the leader's
  own W is the W it won with). The paper's prediction: negotiated residents' bids rise when the
  newcomer arrives, "as if in defence"; W=Q's cannot.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from wlcli.agents import tables
from wlcli.agents.collection import AGENT_NAMES, N_ACTIONS, N_AGENTS, Q_OFFSET, agent_state, best_action
from wlcli.errors import WlError
from wlcli.learning import child, root, run_kernel, threads
from wlcli.selection import arbiters
from wlcli.selection.registry import NEGOTIATED, WQ
from wlcli.world import kernels as K
from wlcli.world.engine import HouseBatch

METHODS = ("wq", "negotiated")
"""The two methods the paper names for it: neither keeps a W table that an arrival would need."""

N_STATS = 10
"""Per world: [0] contested steps, [1] of them won by the newcomer, [2] [3] the residents' best bid
summed without the newcomer and with it, [4] the steps the newcomer was present, [5] the steps it won
in all, [6] [7] the compared steps whose residents' best bid rose with the newcomer, and fell,
[8] the steps the newcomer was drawn to lead first (negotiated), [9] the contested steps whose bids
are compared (those the same resident led first with and without the newcomer)."""


@njit(cache=True, inline="always")
def _choose(method, q, c, xs, b, first, present):
    """(action, winner, its W) of W=Q or negotiated (from first leader `first`) over world b's present agents."""
    if method == WQ:
        return arbiters.wq(q, c, Q_OFFSET, N_ACTIONS, xs, b, present[b])
    a, k, w_k, _ = arbiters.negotiate(q, c, Q_OFFSET, N_ACTIONS, xs, b, present[b], first)
    return a, k, w_k


@njit(cache=True, inline="always")
def residents_bid(method, q, c, xs, b, k, w_k, a_k, present, newcomer):
    """The highest bid among the residents (present, not the newcomer) when a competition ends with
    leader k, its W w_k and its action a_k."""
    top = -1e300
    for i in range(N_AGENTS):
        if i == newcomer or not present[b, i]:
            continue
        if method == WQ:
            _, bid = best_action(q, c, i, xs[b, i])
        elif i == k:
            bid = w_k
        else:
            bid = tables.bid(q, c, Q_OFFSET[i] + xs[b, i] * N_ACTIONS, a_k, N_ACTIONS)
        if bid > top:
            top = bid
    return top


@K.hot
def ecosystem_range(
    lo, hi, method, steps, arrive, leave, newcomer, window, world, q, rng, cf_rng, xs, present, windows, stats
):
    """Worlds lo..hi-1 run collection 0 for `steps` steps, agent `newcomer` present for arrive <= t < leave.

    windows[b, j] sums the global reward of steps j * window ...; stats[b, :] as N_STATS says.
    Negotiated's first leader is a uniform one of the present agents, from rng[b]; the same state's
    competition without the newcomer starts from the same leader, or, where the newcomer was drawn
    to lead, from a resident drawn from cf_rng[b] (those steps are counted, and their bids left out).
    `present` [B, N_AGENTS] is scratch.
    """
    w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr = world
    for b in range(lo, hi):
        for t in range(steps):
            for i in range(N_AGENTS):
                xs[b, i] = agent_state(i, obs, b)
                present[b, i] = True
            inside = arrive <= t < leave
            present[b, newcomer] = inside
            n_present = N_AGENTS if inside else N_AGENTS - 1
            first = -1
            if method == NEGOTIATED:
                first = arbiters.nth_present(present[b], K.rand_int(rng, b, n_present))
            if inside:
                present[b, newcomer] = False
                cf_first = first
                led = method == NEGOTIATED and first == newcomer
                if led:
                    cf_first = arbiters.nth_present(present[b], K.rand_int(cf_rng, b, N_AGENTS - 1))
                    stats[b, 8] += 1
                a_r, k_r, w_r = _choose(method, q, 0, xs, b, cf_first, present)
                present[b, newcomer] = True
                action, k, w_k = _choose(method, q, 0, xs, b, first, present)
                stats[b, 4] += 1
                if k == newcomer:
                    stats[b, 5] += 1
                a_n, _ = best_action(q, 0, newcomer, xs[b, newcomer])
                if a_n != a_r:
                    stats[b, 0] += 1
                    if k == newcomer:
                        stats[b, 1] += 1
                    if not led:  # the same first leader with and without the newcomer
                        without = residents_bid(method, q, 0, xs, b, k_r, w_r, a_r, present, newcomer)
                        with_ = residents_bid(method, q, 0, xs, b, k, w_k, action, present, newcomer)
                        stats[b, 9] += 1
                        stats[b, 2] += without
                        stats[b, 3] += with_
                        if with_ > without:
                            stats[b, 6] += 1
                        elif with_ < without:
                            stats[b, 7] += 1
            else:
                action, k, w_k = _choose(method, q, 0, xs, b, first, present)
            windows[b, t // window] += K.step_world(
                b, action, w, prm, off_dr, off_dc, off_index, dir_code, obs, events, gr
            )
    return -1


MAX_HOUSE_STEPS = 100_000_000
"""The most houses x steps of one probe (each house runs four times): about 6 minutes on 2 cores."""

MAX_POINTS = 10_000_000
"""The most houses x windows of one probe's curves (each run keeps them: 80 MB a run)."""


def check_schedule(houses: int, steps: int, window: int, arrive: int | None = None, leave: int | None = None):
    """(arrive, leave), the newcomer's schedule (default: a third and two thirds of `steps`), after
    checking the sizes (before any learning or allocation); one WlError naming them otherwise."""
    arrive = steps // 3 if arrive is None else arrive
    leave = 2 * steps // 3 if leave is None else leave
    allowed = (
        f"houses {houses}, steps {steps}, window {window}, arrive {arrive}, leave {leave}: allowed are at least "
        "1 house, 3 steps and a window of 1, 0 < arrive < leave < steps, and arrive and leave multiples of "
        "the window"
    )
    if houses < 1 or steps < 3 or window < 1:
        raise WlError(allowed)
    if houses * steps > MAX_HOUSE_STEPS:
        raise WlError(
            f"houses {houses:,} x steps {steps:,}: allowed are up to {MAX_HOUSE_STEPS:,} house-steps (about 6 "
            "minutes on 2 cores; fewer houses or steps)"
        )
    windows = -(-steps // window)
    if houses * windows > MAX_POINTS:
        raise WlError(
            f"houses {houses:,} x {windows:,} windows of {window}: the curves would take "
            f"{houses * windows * 8 * 4 / 1e9:,.1f} GB; allowed are up to {MAX_POINTS:,} points (a longer window)"
        )
    if not 0 < arrive < leave < steps or arrive % window or leave % window:
        raise WlError(allowed)
    return arrive, leave


def run_ecosystem(
    method: str,
    q: np.ndarray,
    world,
    seed,
    newcomer: int,
    houses: int = 20,
    steps: int = 3000,
    arrive: int | None = None,
    leave: int | None = None,
    window: int = 100,
) -> dict:
    """Run one learnt collection q [Q_SIZE] (or [1, Q_SIZE]) in `houses` houses with the newcomer's
    schedule (default: arrives at a third of `steps`, leaves at two thirds). Returns the record."""
    if method not in METHODS:
        raise WlError(f"method {method!r}: the ecosystem probe runs {' or '.join(METHODS)} (no W table to re-learn)")
    if not 0 <= newcomer < N_AGENTS:
        raise WlError(f"newcomer {newcomer}: allowed is an agent 0-{N_AGENTS - 1} ({', '.join(AGENT_NAMES)})")
    arrive, leave = check_schedule(houses, steps, window, arrive, leave)
    q = np.ascontiguousarray(np.asarray(q, dtype=np.float64).reshape(1, -1))
    seq = root(seed)
    house_seeds = [child(seq, 50, h) for h in range(houses)]
    mid = WQ if method == "wq" else NEGOTIATED
    n_windows = -(-steps // window)
    lengths = np.minimum(window, steps - window * np.arange(n_windows))
    t0 = window * np.arange(n_windows)
    before = q.copy()

    def run(lo_t: int, hi_t: int):
        """Every house with the newcomer present for lo_t <= t < hi_t: reward per window [H, W], stats."""
        batch = HouseBatch(world, seeds=house_seeds, threads=threads(houses))
        B = batch.batch
        rng = np.array([child(h, 0).generate_state(1, np.uint64)[0] for h in house_seeds], dtype=np.uint64)
        cf_rng = np.array([child(h, 1).generate_state(1, np.uint64)[0] for h in house_seeds], dtype=np.uint64)
        xs = np.zeros((B, N_AGENTS), np.int64)
        present = np.zeros((B, N_AGENTS), np.bool_)
        windows = np.zeros((B, n_windows))
        stats = np.zeros((B, N_STATS))
        args = (mid, steps, lo_t, hi_t, newcomer, window, batch.worlds, q, rng, cf_rng, xs, present, windows, stats)
        run_kernel(ecosystem_range, batch, args)
        return windows, stats.sum(axis=0)

    # Four runs on the same houses and draws: the schedule, the residents alone throughout
    # ("never"), the newcomer arriving and staying ("stays"), and there throughout ("always"). Until
    # the arrival the schedule and "never" are the same steps, so their difference is the arrival's
    # effect alone, free of how a house's score drifts with its age; until the departure the
    # schedule and "stays" are the same steps, so their difference after it is the departure's.
    sched, s = run(arrive, leave)
    never, _ = run(steps, steps)
    stays, _ = run(arrive, steps)
    always, s_always = run(0, steps)
    assert np.array_equal(q, before)  # nothing is learnt: the tables are as they were

    def per100(windows: np.ndarray, lo_t: int, hi_t: int) -> float:
        inside = (t0 >= lo_t) & (t0 + lengths <= hi_t)
        if not inside.any():
            return float("nan")
        return float(windows[:, inside].sum() / (houses * lengths[inside].sum()) * 100.0)

    def curve(windows: np.ndarray) -> list[float]:
        return (windows.mean(axis=0) / lengths * 100.0).tolist()

    contested, compared = s[0], s[9]
    ratio = lambda a, b: float(a / b) if b else float("nan")  # noqa: E731
    return {
        "method": method,
        "newcomer": AGENT_NAMES[newcomer],
        "houses": houses,
        "steps": steps,
        "arrive": arrive,
        "leave": leave,
        "window": window,
        "score_residents": per100(never, 0, steps),
        "score_all": per100(always, 0, steps),
        "score_before": per100(sched, 0, arrive),
        "score_present": per100(sched, arrive, leave),
        "score_after": per100(sched, leave, steps),
        "arrival_effect": per100(sched, arrive, leave) - per100(never, arrive, leave),
        "departure_effect": per100(sched, leave, steps) - per100(stays, leave, steps),
        "before_difference": per100(sched, 0, arrive) - per100(never, 0, arrive),
        "curve_schedule": curve(sched),
        "curve_residents": curve(never),
        "curve_all": curve(always),
        "present_steps": int(s[4]),
        "newcomer_wins": ratio(s[5], s[4]),
        "newcomer_wins_always": ratio(s_always[5], s_always[4]),
        "contested_share": ratio(contested, s[4]),
        "newcomer_wins_contested": ratio(s[1], contested),
        "newcomer_led_first": ratio(s[8], s[4]),
        "compared_share": ratio(compared, contested),
        "residents_bid_without": ratio(s[2], compared),
        "residents_bid_with": ratio(s[3], compared),
        "bid_rose_share": ratio(s[6], compared),
        "bid_fell_share": ratio(s[7], compared),
    }
