"""The coefficients of wlcli/agents/tanh32.py, and its accuracy over every float32 argument.

    .venv/bin/python studies/speed/tanh_fit.py               # fit and print the coefficients (a few seconds)
    .venv/bin/python studies/speed/tanh_fit.py --exhaustive  # every float32 in [0, 9.25] against tanh (about a minute)

The fit: tanh(x) / x as P(s) / Q(s) in s = x^2 on [0, 81], degrees 5 and 4, Q(0) = 1, by
linearised least squares on the relative error (P(s) - f(s) Q(s) = 0, weighted by 1 / (f Q)),
re-weighted with the last Q 30 times, on 40,000 points clustered toward 0. The coefficients are
then rounded to float32, as the module holds them.
"""

from __future__ import annotations

import sys

import numpy as np


def fit(p: int = 5, q: int = 4, X: float = 9.0, iterations: int = 30):
    x = X * (1 - np.cos(np.linspace(0, np.pi / 2, 40_000)))
    x = x[x > 1e-4]
    s, f = x * x, np.tanh(x) / x
    Q_prev = np.ones_like(s)
    for _ in range(iterations):
        w = 1.0 / (f * Q_prev)
        A = np.hstack([s[:, None] ** np.arange(p + 1), -(f[:, None] * s[:, None] ** np.arange(1, q + 1))])
        scale = np.abs(A).max(0)
        coef, *_ = np.linalg.lstsq(A * w[:, None] / scale, f * w, rcond=None)
        coef = coef / scale
        P, Q = coef[: p + 1], np.concatenate([[1.0], coef[p + 1 :]])
        Q_prev = np.polyval(Q[::-1], s)
    rel = np.abs((np.polyval(P[::-1], s) / Q_prev - f) / f).max()
    return P, Q, rel


def exhaustive() -> None:
    from wlcli.agents.tanh32 import tanh32_array

    top = np.array([9.25], np.float32).view(np.int32)[0]
    worst, total, n = 0, 0, 0
    for start in range(0, top, 1 << 26):
        x = np.arange(start, min(top, start + (1 << 26)), dtype=np.int32).view(np.float32)
        y = np.empty_like(x)
        tanh32_array(x, y)
        want = np.tanh(x.astype(np.float64)).astype(np.float32)
        d = np.abs(y.view(np.int32).astype(np.int64) - want.view(np.int32).astype(np.int64))
        worst, total, n = max(worst, int(d.max())), total + int(d.sum()), n + d.size
    print(f"{n:,} float32 arguments in [0, 9.25]: at most {worst} units in the last place, {total / n:.3f} on average")


if __name__ == "__main__":
    if "--exhaustive" in sys.argv:
        exhaustive()
    else:
        P, Q, rel = fit()
        print(f"relative error of the rational on [0, 9]: {rel:.2e}")
        for name, values in (("P", P), ("Q", Q)):
            print(", ".join(f"{name}{i} = {float(np.float32(c))!r}" for i, c in enumerate(values)))
