"""`make wheel` builds one abi3 wheel that installs into a fresh virtual environment and runs there,
from another directory, with libode and libccd inside it (docs/python.md §7.1). Slow: it builds
the wheel (the release build of `make python` is reused) and installs Gymnasium and numpy."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

EPISODE = """
import gymnasium, activepi
env = gymnasium.make("activepi/Batting-v0", noise="zero")
env.reset(seed=0)
for a in [1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0]:
    obs, reward, terminated, truncated, info = env.step(a)
print(activepi.__file__)
print(round(reward, 4), info["hit_step"], truncated)
"""


@pytest.mark.slow
def test_the_abi3_wheel_installs_into_a_fresh_venv_and_runs_an_episode(tmp_path):
    wheels = tmp_path / "wheels"
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAKE")}
    built = subprocess.run(["make", "-s", "wheel", f"WHEELS={wheels}"], cwd=REPO, env=env, capture_output=True, text=True)
    assert built.returncode == 0, built.stderr[-2000:]
    [wheel] = list(wheels.glob("*.whl"))
    assert "-cp39-abi3-" in wheel.name and wheel.name.endswith("x86_64.whl"), wheel.name
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.startswith("activepi.libs/libode") for n in names), names
    assert any(n.startswith("activepi/_activepi.abi3.so") for n in names), names

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", str(wheel)], check=True, capture_output=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    done = subprocess.run([str(python), "-c", EPISODE], cwd=elsewhere, capture_output=True, text=True, check=True)
    where, result = done.stdout.splitlines()
    assert where.startswith(str(venv)), where  # the installed package, not the worktree's
    # docs/batting-scene.md §3.1: the best zero-noise swing hits at step 4 and carries 6.6798 m.
    assert result == "6.6798 4 True"
