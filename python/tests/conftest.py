"""Shared fixtures of the lyapac Python tests (run by ctest with /usr/bin/python3 -m pytest)."""
import json
import os
import subprocess

import pytest

import lyapac

SOURCE_DIR = os.environ.get("LYAPAC_SOURCE_DIR", os.getcwd())
PAPER_SIM = os.path.join(SOURCE_DIR, "scenarios", "paper-sim.yaml")


@pytest.fixture(scope="session")
def cli():
    """The lyapac CLI built beside the module (ctest sets LYAPAC_CLI)."""
    path = os.environ.get("LYAPAC_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("LYAPAC_CLI not set (run through ctest)")
    return path


def run_cli(cli, *args):
    """Runs the CLI, returns its stdout; fails the test on a non-zero exit."""
    done = subprocess.run([cli, *args], capture_output=True, text=True, cwd=SOURCE_DIR)
    assert done.returncode == 0, done.stderr
    return done.stdout


def cli_json(cli, *args):
    return json.loads(run_cli(cli, *args))


@pytest.fixture()
def paper_sim():
    return lyapac.load_scenario(PAPER_SIM)


@pytest.fixture(scope="session")
def ur10():
    return lyapac.model("ur10")
