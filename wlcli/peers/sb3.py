"""Stable-Baselines3's DQN as a peer of our monolithic Q-learner (issue 21, docs/neural.md).

    model = train_dqn(world, budget=140_000, gamma=0.6, seed=1)    # on wl/HouseRobot-v0
    ev, out = score_dqn(model, world, Protocol(repeats=20), seed=1)  # our protocol, our houses

What is the same as `q`: the experience (140,000 interactions: 100 episodes of 1,400 steps, a new
house each), gamma 0.6, the inputs (the 57-unit one-hot code of the state x that our nets read)
and the protocol that scores it (the houses `wl evaluate --seed S` gives every method). What is
the library's: everything else, at its defaults (MlpPolicy 64-64 ReLU, Adam at 1e-4, a replay
buffer of every step, minibatches of 32 every 4 steps, a target net copied every 10,000 steps,
epsilon from 1 to 0.05 over the first 10% of steps). Nothing is tuned: it is the row a user
would get by reaching for the library.

SB3 seeds the global random streams of numpy, Python and torch (`set_random_seed`); that is the
library's way, and the one place in wl where a global stream is touched. The seed it is given is
a child of ours, so the same `--seed` gives the same row on the CPU.

Needs the optional extra: `pip install -e '.[peers]'`.
"""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np

from wlcli.config import WorldConfig
from wlcli.errors import WlError
from wlcli.learning import Protocol, child, gather, root
from wlcli.results.stats import bootstrap_ci, split_steps
from wlcli.world.engine import HouseBatch, breakdown

NAME = "sb3-dqn"
TITLE = "DQN of Stable-Baselines3, defaults [beyond the paper]"
BUDGET = 140_000
"""Interactions: `q`'s 100 trials x 1,400 steps."""
EPISODE_STEPS = 1_400
GAMMA = 0.6


def _sb3():
    try:
        import stable_baselines3
    except ImportError:
        raise WlError("the peer rows need Stable-Baselines3: pip install -e '.[peers]' (or make peers)") from None
    return stable_baselines3


def one_hot(obs: np.ndarray) -> np.ndarray:
    """obs [..., 8] -> the 57-unit one-hot code [..., 57] float32 that our nets read."""
    from wlcli.families.fullspace.nets import N_INPUTS, hot_indices

    idx = hot_indices(obs)
    out = np.zeros(idx.shape[:-1] + (N_INPUTS,), np.float32)
    np.put_along_axis(out, idx, 1.0, axis=-1)
    return out


def make_env(world: WorldConfig, episode_steps: int = EPISODE_STEPS):
    """wl/HouseRobot-v0 in `world`, episodes of `episode_steps` (a new house each), one-hot observations."""
    import gymnasium as gym

    from wlcli.families.fullspace.nets import N_INPUTS
    from wlcli.world.env import HouseRobotEnv

    class OneHot(gym.ObservationWrapper):
        def __init__(self, env):
            super().__init__(env)
            self.observation_space = gym.spaces.Box(0.0, 1.0, (N_INPUTS,), np.float32)

        def observation(self, observation):
            return one_hot(observation)

    return OneHot(gym.wrappers.TimeLimit(HouseRobotEnv(config=world), max_episode_steps=episode_steps))


def learning_seed(seed: int) -> int:
    """The seed SB3 is given: a child of ours (path 3), as a 31-bit int."""
    return int(child(root(seed), 3).generate_state(1, np.uint32)[0] >> 1)


def train_dqn(world: WorldConfig, budget: int = BUDGET, gamma: float = GAMMA, seed: int = 0, **overrides):
    """SB3's DQN at its defaults (but gamma and `overrides`) for `budget` interactions."""
    sb3 = _sb3()
    if budget < 1:
        raise WlError(f"--budget {budget} is out of range: allowed is at least 1 interaction")
    s = learning_seed(seed)
    env = make_env(world)
    model = sb3.DQN("MlpPolicy", env, gamma=gamma, seed=s, device="cpu", verbose=0, **overrides)
    # a logger that writes nowhere: SB3's default makes an empty folder in the temp dir each run
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(folder=None, output_formats=[]))
    env.reset(seed=s)
    model.learn(total_timesteps=budget, progress_bar=False)
    return model


def greedy(model, obs: np.ndarray) -> np.ndarray:
    """The greedy action of the model's Q-net for obs [B, 8]: [B] int64."""
    import torch

    with torch.inference_mode():
        q = model.q_net(torch.as_tensor(one_hot(obs)))
    return q.argmax(dim=1).numpy().astype(np.int64)


def score_dqn(model, world: WorldConfig, protocol: Protocol, seed: int) -> dict:
    """Our protocol on the houses `wl evaluate --seed seed` gives every method: `wl evaluate --json`'s
    fields that apply to a peer."""
    K_, H = protocol.repeats, protocol.houses
    seq = root(seed)
    house_seeds = [child(seq, 1, j) for j in range(K_ * H)]
    batch = HouseBatch(world, seeds=house_seeds)
    B = batch.batch
    steps = np.tile(split_steps(protocol.steps, H), K_)
    totals = np.zeros(B)
    events = np.zeros((B, batch.events.shape[1]), np.int64)
    for t in range(int(steps.max())):
        live = t < steps
        batch.step(greedy(model, batch.obs))
        totals += np.where(live, batch.reward, 0.0)
        events += np.where(live[:, None], batch.events, 0)
    zeros = np.zeros((B, 1), np.int64)
    none = np.zeros((B, 0), np.int64)  # no agents, no competition, no trace: a peer has none of them
    counters = SimpleNamespace(
        totals=totals, wins=zeros, switches=zeros[:, 0], comp_hist=zeros, updates=zeros[:, 0],
        trace_winner=none, trace_action=none, event_totals=events,
    )  # fmt: skip
    ev = gather(SimpleNamespace(name=NAME), protocol, 1, steps, counters)
    scores = ev.scores[0]
    low, high = bootstrap_ci(scores, np.random.default_rng(child(seq, 2)))
    n_params = int(sum(p.numel() for p in model.q_net.parameters()))
    return {
        "method": NAME,
        "title": TITLE,
        "score_per_100": float(scores.mean()),
        "ci95": [low, high],
        "scores": [float(s) for s in scores],
        "steps": protocol.steps,
        "houses": protocol.houses,
        "repeats": protocol.repeats,
        "parameters": n_params,
        **breakdown(ev.events[0], int(ev.steps_run[0]), world.reward, world.burn_after > 0),
    }


def run_peer(world_name: str, world: WorldConfig, budget: int, seed: int, protocol: Protocol) -> tuple[dict, dict]:
    """Train and score the peer: (summary, config) for its result record."""
    import stable_baselines3

    start = time.perf_counter()
    model = train_dqn(world, budget, GAMMA, seed)
    trained = time.perf_counter() - start
    out = score_dqn(model, world, protocol, seed)
    out.update(seed=seed, wall_s=time.perf_counter() - start, train_s=trained)
    config = {
        "peer": "stable-baselines3 DQN",
        "library_version": stable_baselines3.__version__,
        "budget": budget,
        "episode_steps": EPISODE_STEPS,
        "gamma": GAMMA,
        "learning_seed": learning_seed(seed),
        "hyperparameters": {k: _plain(v) for k, v in vars(model).items() if k in HYPER},
        "world_name": world_name,
        "world": world.to_dict(),
        "evaluate": {"steps": protocol.steps, "houses": protocol.houses, "repeats": protocol.repeats},
    }
    return out, config


HYPER = (
    "learning_rate",
    "buffer_size",
    "learning_starts",
    "batch_size",
    "tau",
    "gamma",
    "train_freq",
    "gradient_steps",
    "target_update_interval",
    "exploration_fraction",
    "exploration_initial_eps",
    "exploration_final_eps",
    "max_grad_norm",
    "policy_kwargs",
)


def _plain(v):
    if isinstance(v, (int, float, str, bool)) or v is None:
        return v
    return str(v)
