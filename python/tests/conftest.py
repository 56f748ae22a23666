"""Shared fixtures: the `activepi` command line the Python results are compared with.

`make test` runs `cargo test` first, which builds `target/debug/activepi`; `ACTIVEPI_CLI` names
another binary. Without either, the CLI is built here once (`cargo build --locked`), with cargo's
progress shown: from scratch this takes minutes."""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli(pytestconfig):
    given = os.environ.get("ACTIVEPI_CLI")
    candidates = [Path(given)] if given else [REPO / "target" / "debug" / "activepi", REPO / "target" / "release" / "activepi"]
    found = next((p for p in candidates if p.is_file()), None)
    if found is None:
        if given:
            pytest.fail(f"ACTIVEPI_CLI={given} is not a file")
        # Outside pytest's capture, so that the build does not look like a hung test.
        with pytestconfig.pluginmanager.getplugin("capturemanager").global_and_fixture_disabled():
            print(f"\nbuilding the activepi CLI for the tests that compare with it ({candidates[0]}, cargo build --locked)", flush=True)
            subprocess.run(["cargo", "build", "--locked", "--bin", "activepi"], cwd=REPO, check=True)
        found = candidates[0]

    def run(*args: str) -> str:
        done = subprocess.run([str(found), *args], cwd=REPO, capture_output=True, text=True)
        assert done.returncode == 0, f"activepi {' '.join(args)} failed: {done.stderr}"
        return done.stdout

    run.json = lambda *args: json.loads(run(*args, "--json"))
    return run
