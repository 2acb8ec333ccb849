"""Same code and seed, same bits, on any x86-64 CPU: the full-space kernels compiled for a plain
x86-64 (SSE2, no AVX or FMA) give the digest they give compiled for this machine's CPU."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent


def _digest(tmp_path: Path, **env) -> str:
    run = subprocess.run(
        [sys.executable, str(HERE / "fullspace_bits.py")],
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"), **env},
        capture_output=True,
        text=True,
        timeout=600,
        cwd=HERE.parent,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    return run.stdout.strip()


@pytest.mark.skipif(sys.platform != "linux" or os.uname().machine != "x86_64", reason="an x86-64 machine")
def test_a_cpu_without_avx_or_fma_gives_the_same_bits(tmp_path):
    from fullspace_bits import digest  # noqa: PLC0415  (the host's compiled kernels, this process)

    plain = _digest(tmp_path, NUMBA_CPU_NAME="x86-64", NUMBA_CPU_FEATURES="")
    assert plain == digest()
