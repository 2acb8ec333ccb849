"""The networks of the full-space methods: stacks of small nets 57 -> H -> 1, in float32.

    nets = NetStack.create(C, M, hidden=10, init=0.1, rngs=[...], activation="tanh", device="cpu")
    values = nets.values_obs(obs)          # obs [C, N, 8] -> [C, N, M]

C collections (independent seeds or population members) each own M nets (9 action nets for
`q`, 5 switch nets for `hierarchical`, 8 W nets for `w-learning-full`): the paper's §3.2, one net
per action, 57 one-hot inputs, 10 hidden units. They are held as four torch tensors in the
layout of `wlcli.families.fullspace.kernels` (nets innermost):

    W1[C, 57, H, M]   b1[C, H, M]   w2[C, H, M]   b2[C, M]      float32

On the CPU every computation runs in those compiled loops on the tensors' own memory
(`torch.from_numpy` shares it): the same bits on any x86-64 CPU. On another device the same
arithmetic runs here in torch (`_replay_q_torch`, `_replay_w_torch`, `values`), equal to the
compiled loops within float32 rounding (tests/test_fullspace.py states the tolerance).

Training is sequential single-sample SGD on 0.5 * err^2 (backward replay, `replay_q` / `replay_w`).
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch

from wlcli.errors import WlError
from wlcli.families.fullspace import kernels as FK
from wlcli.world.engine import STATE_NVEC, compiled_entry, run_split, world_ranges

N_INPUTS = int(STATE_NVEC.sum())  # 57
HOT_OFFSETS = FK.HOT_OFFSETS
ACTIVATIONS = ("tanh", "relu")
LAYOUT = "W1[C,57,H,M] float32"
"""How the saved arrays are laid out (runs made before issue 19 saved W1[C, M, 57, H] in float64)."""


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
    """C x M nets 57 -> H -> 1 (tanh or relu hidden units, linear output), float32."""

    W1: torch.Tensor  # [C, 57, H, M]
    b1: torch.Tensor  # [C, H, M]
    w2: torch.Tensor  # [C, H, M]
    b2: torch.Tensor  # [C, M]
    activation: str = "tanh"

    @classmethod
    def create(cls, C: int, M: int, hidden: int, *, init: float, rngs, activation: str, device: str = "cpu"):
        """Weights uniform in [-init, init], collection c's from rngs[c] (numpy Generators)."""
        shapes = ((N_INPUTS, hidden, M), (hidden, M), (hidden, M), (M,))
        parts = [np.stack([g.uniform(-init, init, size=s) for g in rngs]).astype(np.float32) for s in shapes]
        dev = device_of(device)
        return cls(*(torch.from_numpy(p).to(dev) for p in parts), activation=activation)

    @classmethod
    def from_arrays(cls, arrays: dict, prefix: str, activation: str, device: str = "cpu"):
        """The nets saved by `arrays`, or by a run made before issue 19 (W1[C, M, 57, H], float64)."""
        dev = device_of(device)
        W1, b1, w2, b2 = (np.asarray(arrays[f"{prefix}{k}"]) for k in ("W1", "b1", "w2", "b2"))
        if f"{prefix}layout" not in arrays:  # the old layout: nets first
            W1, b1, w2 = W1.transpose(0, 2, 3, 1), b1.transpose(0, 2, 1), w2.transpose(0, 2, 1)
        parts = [np.ascontiguousarray(a, dtype=np.float32) for a in (W1, b1, w2, b2)]
        return cls(*(torch.from_numpy(p).to(dev) for p in parts), activation=activation)

    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        out = {f"{prefix}{k}": getattr(self, k).detach().cpu().numpy() for k in ("W1", "b1", "w2", "b2")}
        out[f"{prefix}layout"] = np.array(LAYOUT)
        return out

    @property
    def collections(self) -> int:
        return self.W1.shape[0]

    @property
    def nets(self) -> int:
        return self.W1.shape[3]

    @property
    def hidden(self) -> int:
        return self.W1.shape[2]

    @property
    def on_cpu(self) -> bool:
        return self.W1.device.type == "cpu"

    @property
    def relu(self) -> bool:
        return self.activation == "relu"

    @property
    def parameters_per_collection(self) -> int:
        return sum(int(t[0].numel()) for t in (self.W1, self.b1, self.w2, self.b2))

    def __post_init__(self) -> None:
        # The replays change the weights in place, which autograd forbids on tensors that require grad.
        for name in ("W1", "b1", "w2", "b2"):
            t = getattr(self, name)
            if t.requires_grad:
                setattr(self, name, t.detach())

    @property
    def lanes(self) -> int:
        """L: the nets' lanes in the compiled loops, M rounded up to a multiple of kernels.LANES."""
        return -(-self.nets // FK.LANES) * FK.LANES

    @contextmanager
    def kernel_arrays(self, write: bool = False):
        """The compiled loops' view of the nets (CPU only): W1 [C, 57, H, L], b1 and w2 [C, H, L],
        b2 [C, L]. With L = M these are the tensors' own memory; otherwise zero-padded copies,
        written back on leaving when `write`."""
        own = tuple(getattr(self, k).numpy() for k in ("W1", "b1", "w2", "b2"))
        pad = self.lanes - self.nets
        if pad == 0:
            yield own
            return
        arrays = tuple(np.ascontiguousarray(np.pad(a, [(0, 0)] * (a.ndim - 1) + [(0, pad)])) for a in own)
        yield arrays
        if write:
            for mine, padded in zip(own, arrays):
                mine[...] = padded[..., : self.nets]

    def scratch(self, rows: int) -> tuple[np.ndarray, np.ndarray]:
        """Per-row scratch of the compiled loops: hidden units z [rows, H * L] and outputs v [rows, L]."""
        return np.zeros((rows, self.hidden * self.lanes), np.float32), np.zeros((rows, self.lanes), np.float32)

    def _act(self, z: torch.Tensor) -> torch.Tensor:
        return torch.tanh(z) if self.activation == "tanh" else torch.relu(z)

    def values_hot(self, hot: np.ndarray) -> torch.Tensor:
        """hot [C, N, 8] (the hot unit indices of `hot_indices`) -> [C, N, M]; compiled on the CPU."""
        C, N = hot.shape[:2]
        if self.on_cpu:
            flat = np.ascontiguousarray(hot.reshape(C * N, hot.shape[2]), dtype=np.int64)
            cid = np.repeat(np.arange(C, dtype=np.int64), N)
            out = np.zeros((C * N, self.nets), np.float32)
            z, v = self.scratch(1)
            with self.kernel_arrays() as nets:
                FK.net_values(*nets, cid, flat, self.relu, z[0], v[0], out)
            return torch.from_numpy(out.reshape(C, N, self.nets))
        return self.values_torch(torch.from_numpy(hot).to(self.W1.device))

    def values_obs(self, obs: np.ndarray) -> torch.Tensor:
        """obs [C, N, 8] states -> [C, N, M], through the one-hot code."""
        return self.values_hot(hot_indices(obs))

    def values_torch(self, hot: torch.Tensor) -> torch.Tensor:
        """hot [C, N, 8] -> [C, N, M] in torch: the bias, then the 8 hot rows in input order, as the
        compiled loops add them (any device)."""
        C = hot.shape[0]
        cs = torch.arange(C, device=hot.device)[:, None]
        z = self.b1[:, None].expand(-1, hot.shape[1], -1, -1).clone()
        for k in range(hot.shape[2]):
            z += self.W1[cs, hot[:, :, k]]
        h = self._act(z)
        v = self.b2[:, None].expand(-1, hot.shape[1], -1).clone()
        for j in range(h.shape[2]):
            v += self.w2[:, None, j] * h[:, :, j]
        return v

    def replay_q(self, X, A, R, Y, *, sweeps: int, lr: float, gamma: float, threads: int = 1, frozen: bool = False):
        """Backward replay of Q experiences (see kernels.q_replay_range). X, Y hot indices [C, T, 8];
        `frozen`: each sweep's targets from the nets as they stood at its start.

        Returns (writes [C], status [C]): updates made, and -1 or the first non-finite update.
        """
        C, H, M = self.collections, self.hidden, self.nets
        writes = np.zeros(C, np.int64)
        status = np.full(C, -1, np.int64)
        R = np.ascontiguousarray(R, dtype=np.float32)
        X, Y = np.ascontiguousarray(X), np.ascontiguousarray(Y)  # the kernels read rows of hot units
        if not self.on_cpu:
            return self._replay_q_torch(
                X, A, R, Y, sweeps=sweeps, lr=lr, gamma=gamma, writes=writes, status=status, frozen=frozen
            )
        scratch = (*self.scratch(C), np.zeros((C, H), np.float32))
        with self.kernel_arrays(write=True) as nets:
            targets = tuple(np.zeros(a.shape if frozen else (0, *a.shape[1:]), np.float32) for a in nets)
            G = np.full(R.shape, np.float32(gamma), np.float32)  # every experience's discount (none ends an episode)
            args = (*nets, M, X, A, R, Y, sweeps, np.float32(lr), G, self.relu, *scratch, targets)
            _split(FK.q_replay_range, C, (*args, writes, status), threads)
        return writes, status

    def replay_w(self, X, KW, D, *, sweeps: int, lr: float, threads: int = 1):
        """Backward replay of W targets (see kernels.w_replay_range)."""
        C, M = self.collections, self.nets
        writes = np.zeros(C, np.int64)
        status = np.full(C, -1, np.int64)
        D = np.ascontiguousarray(D, dtype=np.float32)
        X = np.ascontiguousarray(X)  # the kernels read rows of hot units
        if not self.on_cpu:
            return self._replay_w_torch(X, KW, D, sweeps=sweeps, lr=lr, writes=writes, status=status)
        scratch = (*self.scratch(C), np.zeros((C, self.lanes), np.float32))
        if D.shape[2] < self.lanes:  # the kernel reads a target for every lane
            D = np.ascontiguousarray(np.pad(D, [(0, 0), (0, 0), (0, self.lanes - D.shape[2])]))
        with self.kernel_arrays(write=True) as nets:
            args = (*nets, M, X, KW, D, sweeps, np.float32(lr), self.relu, *scratch)
            _split(FK.w_replay_range, C, (*args, writes, status), threads)
        return writes, status

    def frozen_copy(self) -> NetStack:
        """The nets as they stand now, apart from later updates (the frozen targets of a sweep)."""
        return NetStack(*(t.clone() for t in (self.W1, self.b1, self.w2, self.b2)), self.activation)

    # -- the torch reference of the same chains (any device; equal to the kernels within rounding) --
    @torch.no_grad()
    def _sample(self, c: torch.Tensor, m: torch.Tensor, hot: torch.Tensor):
        """Hidden units and output of net m[j] of collection c[j] at hot indices hot[j] ([J, 8])."""
        z = self.b1[c, :, m].clone()
        for k in range(hot.shape[1]):
            z += self.W1[c, hot[:, k], :, m]
        h = self._act(z)
        v = self.b2[c, m].clone()
        for j in range(h.shape[1]):
            v += self.w2[c, j, m] * h[:, j]
        return h, v

    @torch.no_grad()
    def _step(self, c, m, hot, h, err, *, lr):
        step = lr * err
        slope = (h > 0).to(h.dtype) if self.relu else 1.0 - h * h
        g = step[:, None] * self.w2[c, :, m] * slope
        self.w2[c, :, m] += step[:, None] * h
        self.b1[c, :, m] += g
        self.b2[c, m] += step
        for k in range(hot.shape[1]):
            self.W1[c, hot[:, k], :, m] += g

    def _replay_q_torch(self, X, A, R, Y, *, sweeps, lr, gamma, writes, status, frozen: bool = False):
        dev = self.W1.device
        C, T = A.shape
        M = self.nets
        X, Y = (np.asarray(a, dtype=np.int64) for a in (X, Y))  # small unsigned types would index as masks
        R = np.asarray(R, dtype=np.float32)
        X, A, R, Y = (torch.from_numpy(np.ascontiguousarray(a)).to(dev) for a in (X, A, R, Y))
        cs = torch.arange(C, device=dev)
        allm = torch.arange(M, device=dev)
        for s in range(sweeps):
            source = self.frozen_copy() if frozen else self
            for t in range(T - 1, -1, -1):
                _, qy = source._sample(cs.repeat_interleave(M), allm.repeat(C), Y[:, t].repeat_interleave(M, 0))
                target = R[:, t] + gamma * qy.view(C, M).max(1).values
                h, q = self._sample(cs, A[:, t], X[:, t])
                err = target - q
                if not torch.isfinite(err).all():
                    bad = int((~torch.isfinite(err)).nonzero()[0, 0])
                    status[bad] = s * T + (T - 1 - t)
                    return writes, status
                self._step(cs, A[:, t], X[:, t], h, err, lr=lr)
                writes += 1
        return writes, status

    def _replay_w_torch(self, X, KW, D, *, sweeps, lr, writes, status):
        dev = self.W1.device
        C, T = KW.shape
        M = self.nets
        X = np.asarray(X, dtype=np.int64)  # small unsigned types would index as masks
        X, KW, D = (torch.from_numpy(np.ascontiguousarray(a)).to(dev) for a in (X, KW, D))
        cs = torch.arange(C, device=dev).repeat_interleave(M)
        ms = torch.arange(M, device=dev).repeat(C)
        for s in range(sweeps):
            for t in range(T - 1, -1, -1):  # every net of every collection at once: they never read each other
                h, v = self._sample(cs, ms, X[cs, t])
                err = D[cs, t, ms] - v
                if not torch.isfinite(err).all():
                    status[int(cs[(~torch.isfinite(err)).nonzero()[0, 0]])] = s * T + (T - 1 - t)
                    return writes, status
                err = torch.where(ms == KW[cs, t], torch.zeros_like(err), err)
                self._step(cs, ms, X[cs, t], h, err, lr=lr)
                writes += M - 1
        return writes, status


def _split(kernel, C: int, args: tuple, threads: int) -> None:
    ranges = world_ranges(C, max(1, min(threads, C)))
    entry = compiled_entry(kernel, (0, C, *args))
    run_split(entry, ranges, args)
