"""The networks of the full-space methods, in torch: stacks of small nets 57 -> H -> 1.

    nets = NetStack.create(C, M, hidden=10, init=0.1, rngs=[...], device="cpu")
    values = nets.values(one_hot_inputs)          # [C, N, 57] -> [C, N, M]

C collections (independent seeds or population members) each own M nets (9 action nets for
`q`, 5 switch nets for `hierarchical`, 8 W nets for `w-learning-full`), held as four tensors so
that all C x M nets run in one batched product (the paper's §3.2: one net per action, 57
one-hot inputs, 10 hidden units). Values are float64, so the CPU replay kernel and this torch
reference agree to rounding.

Training is sequential single-sample SGD on 0.5 * err^2 (replay, `replay_q` / `replay_w`).
On the CPU the chain runs in `wlcli.fullspace.kernels` on the same memory; on any other
device it runs here, step by step, in torch.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch

from wlcli.errors import WlError
from wlcli.fullspace import kernels as FK
from wlcli.world.engine import STATE_NVEC, compiled_entry, run_split, world_ranges

N_INPUTS = int(STATE_NVEC.sum())  # 57
HOT_OFFSETS = np.concatenate([[0], np.cumsum(STATE_NVEC)[:-1]]).astype(np.int64)
ACTIVATIONS = ("tanh", "relu")


def hot_indices(obs: np.ndarray) -> np.ndarray:
    """obs [..., 8] -> the 8 hot unit indices of the 57-unit one-hot code, [..., 8] int64."""
    return np.asarray(obs, dtype=np.int64) + HOT_OFFSETS


def device_of(name: str) -> torch.device:
    """torch.device(name), or a WlError naming what is allowed."""
    try:
        dev = torch.device(name)
        torch.zeros(1, device=dev)
    except (RuntimeError, AssertionError) as err:
        raise WlError(
            f"--device {name!r} is not a torch device usable here ({str(err).splitlines()[0][:80]}...); "
            "allowed: cpu, or an accelerator torch sees (cuda, cuda:1, mps)"
        ) from None
    return dev


@dataclass
class NetStack:
    """C x M nets 57 -> H -> 1 (tanh or relu hidden units, linear output)."""

    W1: torch.Tensor  # [C, M, 57, H]
    b1: torch.Tensor  # [C, M, H]
    w2: torch.Tensor  # [C, M, H]
    b2: torch.Tensor  # [C, M]
    activation: str = "tanh"

    @classmethod
    def create(cls, C: int, M: int, hidden: int, init: float, rngs, activation: str, device: str = "cpu"):
        """Weights uniform in [-init, init], collection c's from rngs[c] (numpy Generators)."""
        shapes = ((M, N_INPUTS, hidden), (M, hidden), (M, hidden), (M,))
        parts = [np.stack([g.uniform(-init, init, size=s) for g in rngs]) for s in shapes]
        dev = device_of(device)
        return cls(*(torch.from_numpy(p).to(dev) for p in parts), activation=activation)

    @classmethod
    def from_arrays(cls, arrays: dict, prefix: str, activation: str, device: str = "cpu"):
        dev = device_of(device)
        parts = [
            torch.from_numpy(np.array(arrays[f"{prefix}{k}"], dtype=np.float64)).to(dev)
            for k in ("W1", "b1", "w2", "b2")
        ]
        return cls(*parts, activation=activation)

    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        return {f"{prefix}{k}": getattr(self, k).detach().cpu().numpy() for k in ("W1", "b1", "w2", "b2")}

    @property
    def collections(self) -> int:
        return self.W1.shape[0]

    @property
    def parameters_per_collection(self) -> int:
        return sum(int(t[0].numel()) for t in (self.W1, self.b1, self.w2, self.b2))

    def _act(self, z: torch.Tensor) -> torch.Tensor:
        return torch.tanh(z) if self.activation == "tanh" else torch.relu(z)

    def __post_init__(self) -> None:
        # The replays change the weights in place, which autograd forbids on tensors that require
        # grad; and with none requiring it, `values` builds no graph without torch.no_grad(), whose
        # entry and exit cost about 5 us a call (a tenth of a learning step of `q`).
        for name in ("W1", "b1", "w2", "b2"):
            t = getattr(self, name)
            if t.requires_grad:
                setattr(self, name, t.detach())

    def values(self, inputs: torch.Tensor) -> torch.Tensor:
        """inputs [C, N, 57] (the one-hot codes) -> net outputs [C, N, M]."""
        z = torch.einsum("cnd,cmdh->cnmh", inputs.to(self.W1.dtype), self.W1) + self.b1[:, None]
        return (self._act(z) * self.w2[:, None]).sum(-1) + self.b2[:, None]

    def values_obs(self, obs: np.ndarray) -> torch.Tensor:
        """obs [C, N, 8] states -> [C, N, M], through the one-hot code."""
        return self.values_hot(hot_indices(obs))

    def values_hot(self, hot: np.ndarray) -> torch.Tensor:
        """hot [C, N, 8] (the hot unit indices of `hot_indices`) -> [C, N, M]."""
        C, N = hot.shape[:2]
        x = torch.zeros(C, N, N_INPUTS, dtype=self.W1.dtype, device=self.W1.device)
        x.scatter_(2, torch.from_numpy(hot).to(self.W1.device), 1.0)
        return self.values(x)

    @contextmanager
    def _by_input(self):
        """The CPU kernels' view of the nets: W1 laid out by input unit ([C, 57, M, H], a copy,
        written back on leaving), the other three the tensors' own memory."""
        W1 = self.W1.numpy()
        W1t = np.ascontiguousarray(W1.transpose(0, 2, 1, 3))
        yield (W1t, self.b1.numpy(), self.w2.numpy(), self.b2.numpy())
        W1[...] = W1t.transpose(0, 2, 1, 3)

    def _scratch(self):
        """The kernels' per-collection scratch: inputs/hidden units and first-layer steps, [C, M, H]."""
        shape = self.b1.shape
        return np.zeros(shape), np.zeros(shape)

    def replay_q(self, X, A, R, Y, sweeps: int, lr: float, gamma: float, threads: int = 1):
        """Backward replay of Q experiences (see kernels.q_replay_range). X, Y hot indices [C, T, 8].

        Returns (writes [C], status [C]): updates made, and -1 or the first non-finite update.
        """
        C = self.collections
        writes = np.zeros(C, np.int64)
        status = np.full(C, -1, np.int64)
        if self.W1.device.type != "cpu":
            return self._replay_q_torch(X, A, R, Y, sweeps, lr, gamma, writes, status)
        with self._by_input() as nets:
            args = (*nets, X, A, R, Y, sweeps, lr, gamma, self.activation == "relu", *self._scratch(), writes, status)
            _split(FK.q_replay_range, C, args, threads)
        return writes, status

    def replay_w(self, X, KW, D, sweeps: int, lr: float, threads: int = 1):
        """Backward replay of W targets (see kernels.w_replay_range)."""
        C = self.collections
        writes = np.zeros(C, np.int64)
        status = np.full(C, -1, np.int64)
        if self.W1.device.type != "cpu":
            return self._replay_w_torch(X, KW, D, sweeps, lr, writes, status)
        with self._by_input() as nets:
            args = (*nets, X, KW, D, sweeps, lr, self.activation == "relu", *self._scratch(), writes, status)
            _split(FK.w_replay_range, C, args, threads)
        return writes, status

    # -- the torch reference of the same chains (any device; tested equal to the kernels) --
    @torch.no_grad()
    def _sample(self, c: torch.Tensor, m: torch.Tensor, hot: torch.Tensor):
        """Hidden units and output of net m[j] of collection c[j] at hot indices hot[j] ([J, 8])."""
        z = self.W1[c[:, None], m[:, None], hot].sum(1) + self.b1[c, m]
        h = self._act(z)
        return h, (h * self.w2[c, m]).sum(-1) + self.b2[c, m]

    @torch.no_grad()
    def _step(self, c, m, hot, h, err, lr):
        slope = (h > 0).to(h.dtype) if self.activation == "relu" else 1.0 - h * h
        g = err[:, None] * self.w2[c, m] * slope
        self.w2[c, m] += lr * err[:, None] * h
        self.b1[c, m] += lr * g
        self.W1[c[:, None], m[:, None], hot] += lr * g[:, None, :]
        self.b2[c, m] += lr * err

    def _replay_q_torch(self, X, A, R, Y, sweeps, lr, gamma, writes, status):
        dev = self.W1.device
        C, T = A.shape
        M = self.W1.shape[1]
        X, A, R, Y = (torch.from_numpy(np.ascontiguousarray(a)).to(dev) for a in (X, A, R, Y))
        cs = torch.arange(C, device=dev)
        allm = torch.arange(M, device=dev)
        for _s in range(sweeps):
            for t in range(T - 1, -1, -1):
                _, qy = self._sample(cs.repeat_interleave(M), allm.repeat(C), Y[:, t].repeat_interleave(M, 0))
                target = R[:, t] + gamma * qy.view(C, M).max(1).values
                h, q = self._sample(cs, A[:, t], X[:, t])
                err = target - q
                if not torch.isfinite(err).all():
                    bad = int((~torch.isfinite(err)).nonzero()[0, 0])
                    status[bad] = _s * T + (T - 1 - t)
                    return writes, status
                self._step(cs, A[:, t], X[:, t], h, err, lr)
                writes += 1
        return writes, status

    def _replay_w_torch(self, X, KW, D, sweeps, lr, writes, status):
        dev = self.W1.device
        C, T = KW.shape
        M = self.W1.shape[1]
        X, KW, D = (torch.from_numpy(np.ascontiguousarray(a)).to(dev) for a in (X, KW, D))
        for _s in range(sweeps):
            for t in range(T - 1, -1, -1):
                for i in range(M):  # net by net, in the kernel's order
                    cs = (KW[:, t] != i).nonzero()[:, 0]
                    if len(cs) == 0:
                        continue
                    m = torch.full_like(cs, i)
                    h, v = self._sample(cs, m, X[cs, t])
                    err = D[cs, t, i] - v
                    if not torch.isfinite(err).all():
                        status[int(cs[0])] = _s * T + (T - 1 - t)
                        return writes, status
                    self._step(cs, m, X[cs, t], h, err, lr)
                    writes[cs.cpu().numpy()] += 1
        return writes, status


def _split(kernel, C: int, args: tuple, threads: int) -> None:
    ranges = world_ranges(C, max(1, min(threads, C)))
    entry = compiled_entry(kernel, (0, C, *args))
    run_split(entry, ranges, args)
