"""Probes of the nets (issue 21): measurements that separate what a method's pieces can do.

    rows = agents_probe(plan)        # each agent's greedy action against its goal's straight move
    out = capacity_probe(plan, ...)  # the paper's nets fitted to a lookup table's values, then scored

`agents`: Hierarchical Q-learning's switch can only obey its agents, so their tables bound it. For
every subspace state in which an agent's goal has a direction (dirt, the plug, smoke, a human), the
probe compares the agent's greedy action with the straight move there (toward it; away from
family), as the plain program would move.

`capacity`: can 9 nets of the paper's shape (one per action, 57 one-hot inputs, H hidden units)
hold a policy as good as a lookup table's at all? A `q-table` is learnt (with its own recipe's
settings), the states its greedy
policy visits are collected, the nets are fitted to the table's values there by supervised
regression (the replay with gamma 0: every target is a table value), and the nets' greedy
policy is scored beside the table's, on the same houses.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from wlcli.agents.collection import AGENT_NAMES, Q_OFFSET
from wlcli.errors import WlError
from wlcli.experiment.collection import evaluate, learn, summary
from wlcli.experiment.plan import Plan
from wlcli.learning import child, root
from wlcli.world import kernels as K

STRAIGHT_GOALS = {
    0: "dirt (bag not full)",
    1: "the plug",
    5: "a human, not family",
    6: "away from family",
    7: "smoke",
}
"""The agents whose goal has a direction in their own state, and what they move toward."""


def straight_moves(agent: int) -> list[tuple[int, int, str]]:
    """(state, straight move, which) of every subspace state of `agent` in which its goal has a
    direction 0-7: toward it, or away from identified family (A_m)."""
    out = []
    for direction in range(8):
        if agent == 0:  # A_d senses (d, i): dirt, bag not full
            out.append((direction * 2 + 0, direction, "seen"))
        elif agent == 1:  # A_p senses (p)
            out.append((direction, direction, "seen"))
        elif agent == 5:  # A_s senses (h, c): toward a human not yet identified or a stranger
            out += [(direction * 3 + 0, direction, "not identified"), (direction * 3 + 2, direction, "stranger")]
        elif agent == 6:  # A_m: away from identified family
            out.append((direction * 3 + 1, (direction + 4) % 8, "family"))
        elif agent == 7:  # A_f senses (f, w_f): smoke in sight, or behind a wall
            out += [(direction * 2 + 0, direction, "in sight"), (direction * 2 + 1, direction, "through a wall")]
    return out


@dataclass(frozen=True)
class AgentRow:
    agent: str
    case: str
    states: int
    straight: int
    """States whose greedy action is the straight move."""
    within_45: int
    """States whose greedy action is the straight move or one of its two neighbours."""


def _angle(a: int, b: int) -> int:
    return min((a - b) % 8, (b - a) % 8) if a < 8 and b < 8 else 8


def agents_probe(plan: Plan, seed: int | None = None) -> list[AgentRow]:
    """Learn the plan's collection (its Q phase) and compare the five agents' greedy actions with the
    straight moves, case by case."""
    m = plan.method
    if not m.uses_q:
        raise WlError(f"--method {m.name}: it has no agents' tables to probe; give a method that learns them")
    learning = replace(plan.learn, w_steps=0)
    if m.full_space:  # the agents as hierarchical and w-learning-full learn them: the tabular Q phase
        from wlcli.selection.registry import get_method

        weights = np.ones(8) if m.name == "hierarchical" else plan.weights
        learnt = learn(get_method("wq"), weights, plan.world, learning, plan.seed if seed is None else seed)
    else:
        learnt = learn(m, plan.weights, plan.world, learning, plan.seed if seed is None else seed)
    return compare_agents(learnt.q[0])


def compare_agents(q: np.ndarray) -> list[AgentRow]:
    """The probe's rows for one collection's Q tables q [Q_SIZE]."""
    rows = []
    for agent in STRAIGHT_GOALS:
        cases: dict[str, list] = {}
        for state, move, case in straight_moves(agent):
            base = Q_OFFSET[agent] + state * K.N_ACTIONS
            greedy = int(np.argmax(q[base : base + K.N_ACTIONS]))
            cases.setdefault(case, []).append((greedy == move, _angle(greedy, move) <= 1))
        for case, hits in cases.items():
            rows.append(AgentRow(AGENT_NAMES[agent], case, len(hits), sum(h for h, _ in hits), sum(n for _, n in hits)))
    return rows


def capacity_probe(plan: Plan, samples: int = 100_000, sweeps: int = 20, lr: float | None = None) -> dict:
    """The paper's nets (plan.learn's hidden units and activation) fitted to a q-table's values on the
    states the table's greedy policy visits, then scored beside it (same houses, the plan's protocol).

    Returns the two scores with intervals, the fit's error on held-out visited states, and how often
    the nets' greedy action is the table's there.
    """
    from wlcli.experiment.plan import method_recipe
    from wlcli.families.fullspace.methods import NET_PREFIX
    from wlcli.families.fullspace.nets import NetStack, hot_indices
    from wlcli.learning import LearnConfig
    from wlcli.recipe import build
    from wlcli.selection.registry import get_method
    from wlcli.world.engine import HouseBatch

    seq = root(plan.seed)
    table_m, q_m = get_method("q-table"), get_method("q")
    own = method_recipe("q-table")  # the table learns as its own recipe says (its tuned rate)
    table_learning = build(LearnConfig, plan.learn, own.learn if own else {}, "recipes/found/q-table.toml [learn]")
    table = learn(table_m, np.ones(8), plan.world, table_learning, child(seq, 20))
    values = table.extra["table"][0].reshape(-1, K.N_ACTIONS)
    # the states the table's greedy policy visits, in houses of their own
    obs = _greedy_states(values, plan.world, samples, child(seq, 21), HouseBatch)
    rng = np.random.default_rng(child(seq, 22))
    order = rng.permutation(len(obs))
    fit, test = obs[order[: int(0.8 * len(obs))]], obs[order[int(0.8 * len(obs)) :]]
    index = _full_index(fit)
    hot = hot_indices(fit)
    T = len(fit) * K.N_ACTIONS
    X = np.repeat(hot, K.N_ACTIONS, axis=0)
    A = np.tile(np.arange(K.N_ACTIONS), len(fit))
    R = values[np.repeat(index, K.N_ACTIONS), A].astype(np.float32)
    shuffle = rng.permutation(T)  # supervised: no trajectory to follow backward
    X, A, R = X[shuffle][None], A[shuffle][None], R[shuffle][None]
    L = plan.learn
    nets = NetStack.create(
        1, K.N_ACTIONS, L.hidden, init=L.net_init, rngs=[np.random.default_rng(child(seq, 23))], activation=L.activation
    )
    nets.replay_q(X, A, R, X, sweeps=sweeps, lr=lr or L.net_lr, gamma=0.0)
    predicted = nets.values_obs(test[None])[0].numpy()
    truth = values[_full_index(test)]
    learnt = replace(table, method="q", extra={**nets.arrays(NET_PREFIX), "activation": np.array(L.activation)})
    learnt.extra["replay_updates"] = np.array([sweeps * T])
    out = {"samples": int(len(obs)), "sweeps": sweeps, "lr": float(lr or L.net_lr), "hidden": L.hidden}
    for name, method, collection in (("table", table_m, table), ("nets", q_m, learnt)):
        ev = evaluate(method, collection, plan.world, plan.protocol, plan.seed)
        s = summary(method, collection, ev, 0, plan.seed, world=plan.world)
        out[name] = {"score": s["score_per_100"], "ci95": s["ci95"], "stuck_rate": s["stuck_rate"]}
    out["fit_rmse"] = float(np.sqrt(((predicted - truth) ** 2).mean()))
    out["value_sd"] = float(truth.std())
    out["greedy_agreement"] = float((predicted.argmax(1) == truth.argmax(1)).mean())
    return out


def _full_index(obs: np.ndarray) -> np.ndarray:
    return np.ravel_multi_index(tuple(np.asarray(obs).T), tuple(K.STATE_NVEC))


def _greedy_states(values: np.ndarray, world, samples: int, seed, HouseBatch) -> np.ndarray:
    """States visited by the table's greedy policy: 100 worlds of their own, `samples` states in all."""
    B = 100
    batch = HouseBatch(world, seeds=[child(seed, b) for b in range(B)])
    out = np.zeros((samples, 8), np.int64)
    n = 0
    while n < samples:
        take = min(B, samples - n)
        out[n : n + take] = batch.obs[:take]
        n += take
        batch.step(values[_full_index(batch.obs)].argmax(1))
    return out


def fixed_switch(obs: np.ndarray) -> np.ndarray:
    """The plain hierarchy's order as `agent-hierarchy` obeys it, for states obs [N, 8]: the agent
    index 0-7 (fire sensed: A_f; a human: A_m if family, else A_s; a full bag: A_p; else A_d)."""
    obs = np.asarray(obs)
    out = np.where(obs[:, K.S_I] == 1, 1, 0)  # A_p, else A_d
    human = obs[:, K.S_H] != K.NONE_VISIBLE
    out = np.where(human, np.where(obs[:, K.S_C] == 1, 6, 5), out)  # A_m / A_s
    return np.where(obs[:, K.S_F] != K.NONE_VISIBLE, 7, out)  # A_f


def switch_probe(plan: Plan, samples: int = 100_000, sweeps: int = 20, lr: float | None = None) -> dict:
    """Hierarchical Q-learning's switch, four ways over the same learnt agents (issue 21): learnt from
    scratch (the method as it is); the fixed switch of the plain hierarchy (`agent-hierarchy`);
    switch nets fitted to imitate the fixed switch (targets 1 for the agent it obeys, 0 for the
    others, on the states it visits); and those nets then learnt on by the method's own Q-learning.

    `plan` is hierarchical's. Every row is scored on the plan's houses; the imitation's fit is
    reported as how often its greedy agent is the fixed switch's on held-out visited states.
    """
    from wlcli.agents.collection import HIERARCHICAL_AGENTS
    from wlcli.experiment.stepper import Stepper
    from wlcli.families.fullspace.methods import NET_PREFIX, learn_full
    from wlcli.families.fullspace.nets import NetStack, hot_indices
    from wlcli.selection.registry import get_method

    if plan.method.name != "hierarchical":
        raise WlError(f"the switch probe is hierarchical's: --recipe {plan.method.name} is not")
    seq = root(plan.seed)
    hier, fixed = plan.method, get_method("agent-hierarchy")
    L = plan.learn
    seeds = [child(seq, 0, 0)]
    scratch = learn_full(hier, plan.weights[None], plan.world, L, seeds)
    agents = scratch.q
    obeyed = replace(scratch, method=fixed.name, extra={})
    # the states the fixed switch visits over these agents, in houses of their own
    per, parts = 10, []
    for j in range(per):
        stepper = Stepper(fixed, obeyed, plan.world, child(seq, 30, j))
        parts.append(np.array([stepper.step().state for _ in range(samples // per)]))
    obs = np.concatenate(parts)
    rng = np.random.default_rng(child(seq, 31))
    order = rng.permutation(len(obs))
    fit, test = obs[order[: int(0.8 * len(obs))]], obs[order[int(0.8 * len(obs)) :]]
    slot = {agent: i for i, agent in enumerate(HIERARCHICAL_AGENTS)}
    target = np.array([slot[int(a)] for a in fixed_switch(fit)])
    M = len(HIERARCHICAL_AGENTS)
    X = np.repeat(hot_indices(fit), M, axis=0)
    A = np.tile(np.arange(M), len(fit))
    R = (A == np.repeat(target, M)).astype(np.float32)
    shuffle = rng.permutation(len(A))
    X, A, R = X[shuffle][None], A[shuffle][None], R[shuffle][None]
    nets = NetStack.create(
        1, M, L.hidden, init=L.net_init, rngs=[np.random.default_rng(child(seq, 32))], activation=L.activation
    )
    nets.replay_q(X, A, R, X, sweeps=sweeps, lr=lr or L.net_lr, gamma=0.0)
    picked = nets.values_obs(test[None])[0].numpy().argmax(1)
    truth = fixed_switch(test)
    agreement = float((np.array(HIERARCHICAL_AGENTS)[picked] == truth).mean())
    majority = float(np.bincount(truth).max() / truth.size)  # always naming the commonest agent
    arrays = {**nets.arrays(NET_PREFIX), "activation": np.array(L.activation), "replay_updates": np.array([0])}
    imitation = replace(scratch, extra={k: np.array(v, copy=True) for k, v in arrays.items()})
    onward = learn_full(hier, plan.weights[None], plan.world, L, seeds, start_q=agents, start_nets=nets)
    out = {"samples": int(len(obs)), "sweeps": sweeps, "lr": float(lr or L.net_lr), "agreement": agreement}
    out["majority"] = majority
    rows = (
        ("learnt from scratch", hier, scratch),
        ("the fixed switch", fixed, obeyed),
        ("imitating the fixed switch", hier, imitation),
        ("imitation, then Q-learning", hier, onward),
    )
    out["rows"] = []
    for name, method, collection in rows:
        ev = evaluate(method, collection, plan.world, plan.protocol, plan.seed)
        s = summary(method, collection, ev, 0, plan.seed, world=plan.world)
        out["rows"].append(
            {"switch": name, "score": s["score_per_100"], "ci95": s["ci95"], "win_share": s["win_share"]}
        )
    return out


Q_PHASE_VARIANTS: tuple[tuple[str, object], ...] = (
    ("the recipe's", lambda L: {}),
    ("a quarter as long", lambda L: {"q_steps": max(1000, L.q_steps // 4)}),
    ("5 x as long", lambda L: {"q_steps": L.q_steps * 5}),
    ("rate / 4", lambda L: {"alpha": L.alpha / 4}),
    ("rate x 4", lambda L: {"alpha": min(1.0, L.alpha * 4)}),
    ("no starting noise", lambda L: {"q_init": 0.0}),
)
"""The Q phase's settings the q-phase probe varies, each from the method's own recipe (issue 21):
its length, its learning rate, the noise the tables start with. Its actions stay uniform random:
that is the Q phase as every agent-based method learns it. (The quarter is at least 1,000 steps and
the faster rate at most 1; the records hold the values used.)"""


def q_phase_probe(methods, seeds, scale: str = "paper", sets=None, *, world: str | None = None, tick=None) -> dict:
    """What the Q phase does to the agents and to every method built on them (issue 21).

    For each method, seed and variant of `Q_PHASE_VARIANTS`: the method's collection is learnt with
    that Q phase and scored by the plan's protocol (a variant meets the same houses and draws as the
    recipe's at the same seed, so the differences are paired), and its agents' greedy actions are
    compared with the straight moves (`compare_agents`). Returns {"scores": [...], "agents": [...]},
    one row per (method, variant, seed), and per case of the agents' comparison.
    """
    from wlcli.experiment.pipeline import score_plan
    from wlcli.experiment.plan import resolve
    from wlcli.selection.registry import get_method

    methods, seeds = list(methods), list(seeds)
    if not methods or not seeds or len(set(methods)) < len(methods) or len(set(seeds)) < len(seeds):
        raise WlError(f"--methods {methods} / --seeds {seeds}: give at least one of each, none twice")
    for name in methods:  # every method checked before anything is learnt
        if not get_method(name).uses_q:
            raise WlError(f"--methods {name}: it has no agents' tables; give methods built on the agents")
    scores, agents = [], []
    for name in methods:
        for seed in seeds:
            base = resolve(name, seed=seed, scale=scale, sets=list(sets or []), world=world)
            for variant, change in Q_PHASE_VARIANTS:
                plan = replace(base, learn=replace(base.learn, **change(base.learn)))
                learnt = learn(plan.method, plan.weights, plan.world, plan.learn, plan.seed)
                s = score_plan(plan, learnt)
                L = plan.learn
                key = {"method": name, "variant": variant, "seed": seed}
                scores.append(
                    {**key, "q_steps": L.q_steps, "alpha": L.alpha, "q_init": L.q_init, "score": s["score_per_100"]}
                    | {"ci_low": s["ci95"][0], "ci_high": s["ci95"][1], "stuck_rate": s["stuck_rate"]}
                )
                for r in compare_agents(learnt.q[0]):
                    agents.append(
                        {**key, "agent": r.agent, "case": r.case, "states": r.states}
                        | {"straight": r.straight, "within_45": r.within_45}
                    )
                if tick is not None:
                    tick()
    protocol = {"repeats": plan.protocol.repeats, "houses": plan.protocol.houses, "steps": plan.protocol.steps}
    return {"methods": list(methods), "seeds": list(seeds), "protocol": protocol, "scores": scores, "agents": agents}


def q_phase_summary(record: dict) -> list[dict]:
    """Per method and variant: the mean score over seeds, its paired difference from the recipe's Q
    phase (mean, a 95% bootstrap interval over the seeds, and in how many seeds the variant scored
    higher), and A_f's straight moves toward smoke through a wall (of 8 states, summed over seeds)."""
    import pandas as pd

    from wlcli.results.stats import bootstrap_ci

    s = pd.DataFrame(record["scores"])
    a = pd.DataFrame(record["agents"])
    recipe = s[s.variant == Q_PHASE_VARIANTS[0][0]].set_index(["method", "seed"]).score
    s["diff"] = s.score - recipe.reindex(pd.MultiIndex.from_frame(s[["method", "seed"]])).to_numpy()
    wall = a[(a.agent == "A_f") & (a.case == "through a wall")]
    streams = np.random.SeedSequence(0).spawn(len(s.groupby(["method", "variant"])))
    out = []
    order = [v for v, _ in Q_PHASE_VARIANTS]
    for j, ((method, variant), g) in enumerate(s.groupby(["method", "variant"], sort=False)):
        w = wall[(wall.method == method) & (wall.variant == variant)]
        low, high = bootstrap_ci(g["diff"].to_numpy(), np.random.default_rng(streams[j]))
        out.append(
            {
                "method": method,
                "variant": variant,
                "seeds": int(len(g)),
                "mean": float(g.score.mean()),
                "diff": float(g["diff"].mean()),
                "diff_low": low,
                "diff_high": high,
                "higher": int((g["diff"] > 0).sum()),
                "fire_wall_straight": int(w.straight.sum()),
                "fire_wall_states": int(w.states.sum()),
                "stuck_rate": float(g.stuck_rate.mean()),
            }
        )
    methods = list(dict.fromkeys(s.method))
    out.sort(key=lambda r: (methods.index(r["method"]), order.index(r["variant"])))
    return out


OPPORTUNISM_MARGIN = 0.1
"""[ours] An action serves an agent when its Q there is within this share of the agent's range of
Q over the actions (max - min in its state) of its best (issue 24)."""
OPPORTUNISM_LIVE = 0.25
"""[ours] An agent has a stake in a state when its range of Q over the actions there is at least
this share of its widest range over all its states (its goal is in play, not merely present)."""


def served(
    rows: np.ndarray, action: int, winner: int, widest: np.ndarray | None = None, margin: float = OPPORTUNISM_MARGIN
) -> np.ndarray:
    """rows [8, 9]: each agent's Q over the 9 actions in its own state -> bool [8]: agent i, not the
    winner and with a stake here (its range at least OPPORTUNISM_LIVE of `widest[i]`, its widest
    range anywhere; any range above 0 when not given), is served by `action`."""
    rows = np.asarray(rows, dtype=np.float64)
    best, worst = rows.max(axis=1), rows.min(axis=1)
    spread = best - worst
    floor = 1e-12 if widest is None else np.maximum(1e-12, OPPORTUNISM_LIVE * np.asarray(widest))
    out = (spread >= floor) & (rows[:, action] >= best - margin * spread)
    if winner >= 0:
        out[winner] = False
    return out


def opportunism_probe(plan: Plan, houses: int = 10, steps: int = 2000, margin: float = OPPORTUNISM_MARGIN) -> dict:
    """How often a method's executed action also serves an agent other than the one it obeyed, and how
    often the obeyed agent changes (issue 24's measure). The agents that judge "serves" are one
    reference collection for every method: the 8 agents of a W=Q Q phase (its recipe's settings,
    rewards 1/0) learnt at the plan's seed, so that methods without agents (the fixed programs, the
    monolithic nets) are measured by the same yardstick. `houses` houses of `steps` steps each."""
    from wlcli.agents.collection import AGENT_NAMES, N_AGENTS, N_STATES, Q_OFFSET, agent_state
    from wlcli.experiment.plan import method_recipe
    from wlcli.experiment.stepper import Stepper
    from wlcli.learning import LearnConfig
    from wlcli.recipe import build
    from wlcli.selection.registry import get_method

    seq = root(plan.seed)
    wq = get_method("wq")
    own = method_recipe("wq")
    ref_learning = build(LearnConfig, plan.learn, own.learn if own else {}, "recipes/found/wq.toml [learn]")
    reference = learn(wq, np.ones(N_AGENTS), plan.world, ref_learning, child(seq, 40)).q[0]
    tables = [
        reference[Q_OFFSET[i] : Q_OFFSET[i] + N_STATES[i] * K.N_ACTIONS].reshape(-1, K.N_ACTIONS) for i in range(8)
    ]
    widest = np.array([(t.max(axis=1) - t.min(axis=1)).max() for t in tables])
    learnt = learn(plan.method, plan.weights, plan.world, plan.learn, plan.seed)
    per_agent = np.zeros(N_AGENTS)
    opportune = switches = obeyed = total = 0
    for h in range(houses):
        stepper = Stepper(plan.method, learnt, plan.world, child(seq, 41, h))
        prev = None
        for _ in range(steps):
            t = stepper.step()
            winner = AGENT_NAMES.index(t.winner) if t.winner else -1
            obs = np.asarray(t.state)[None]
            rows = np.stack([tables[i][agent_state(i, obs, 0)] for i in range(N_AGENTS)])
            hit = served(rows, t.action, winner, widest, margin)
            per_agent += hit
            opportune += bool(hit.any())
            if winner >= 0:
                obeyed += 1
                switches += prev is not None and winner != prev
                prev = winner
            total += 1
    return {
        "method": plan.method.name,
        "live": OPPORTUNISM_LIVE,
        "houses": houses,
        "steps": steps,
        "margin": margin,
        "opportune_share": opportune / total,
        "served_share": {name: float(per_agent[i] / total) for i, name in enumerate(AGENT_NAMES)},
        "goal_switches_per_100": (100.0 * switches / max(1, obeyed)) if obeyed else None,
    }
