"""The package a stranger installs: a wheel built from this checkout, installed into a fresh
environment outside it, runs from a folder that is not the repository (issue 35).

The fresh environment borrows the dependencies of the test's own (a path to its site-packages in
a .pth file, which Python adds without running that folder's own .pth hooks, so the editable
install of this checkout stays out), and gets the wheel itself with --no-deps: what is tested is
the wheel's content (code, recipes, presets, found strengths), not PyPI.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """The bin/ folder of a fresh environment holding only the wheel of this checkout."""
    root = tmp_path_factory.mktemp("wheel")
    pip = [sys.executable, "-m", "pip"]
    built = subprocess.run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(root / "dist"), str(REPO)],
        capture_output=True, text=True, cwd=root,
    )  # fmt: skip
    assert built.returncode == 0, built.stderr[-3000:]
    (wheel,) = (root / "dist").glob("wlcli-*.whl")
    env = root / "env"
    venv.EnvBuilder(with_pip=False).create(env)
    purelib = subprocess.run(
        [str(env / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    Path(purelib, "borrowed-dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    done = subprocess.run(
        [*pip, "--python", str(env / "bin" / "python"), "install", "--no-deps", "-q", str(wheel)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return env / "bin"


def _wl(bin_dir: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run([str(bin_dir / "wl"), *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=900)


def test_the_wheel_runs_outside_the_checkout(installed, tmp_path):
    probe = "import wlcli, wlcli.paths as p; print(wlcli.__file__); print(p.recipes_dir())"
    where = subprocess.run(
        [str(installed / "python"), "-c", probe],
        capture_output=True, text=True, cwd=tmp_path, check=True,
    ).stdout.split()  # fmt: skip
    assert not where[0].startswith(str(REPO)), f"the checkout's wlcli was imported: {where[0]}"
    assert where[1].startswith(str(Path(where[0]).parent)), f"recipes not from the wheel: {where[1]}"

    methods = _wl(installed, tmp_path, "methods")
    assert methods.returncode == 0, methods.stderr
    assert "recipes/found/strengths/default.toml" in methods.stdout.replace("\n", "") or "found" in methods.stdout

    house = _wl(installed, tmp_path, "evaluate", "--method", "negotiated", "--scale", "quick", "--json")
    assert house.returncode == 0, house.stderr[-3000:]
    record = json.loads(house.stdout.strip().splitlines()[-1])
    shipped = (REPO / "recipes" / "found" / "strengths" / "default.toml").read_text()
    assert f"d = {record['weights']['d']!r}" in shipped.split("[negotiated]")[1].split("[")[0]

    ant = _wl(installed, tmp_path, "evaluate", "--problem", "ant", "--method", "negotiated")
    assert ant.returncode == 0, ant.stderr[-3000:]
    assert not any(tmp_path.iterdir()), "nothing is written where it runs unless asked"
