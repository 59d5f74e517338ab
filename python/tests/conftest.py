"""Fixtures of the fmp Python tests: the package and CLI of one build, and tiny databases the CLI makes."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("FMP_BUILD_DIR", ROOT / "build"))
FMP_CLI = BUILD / "cli" / "fmp"

try:
    import fmp  # noqa: F401 - on sys.path through PYTHONPATH or the set-up's .pth
except ImportError:
    sys.path.insert(0, str(BUILD / "python"))


def run_cli(*args):
    """stdout of `fmp ARGS...` (the build's CLI); a failure shows its stderr."""
    done = subprocess.run([str(FMP_CLI), *map(str, args)], capture_output=True, text=True)
    if done.returncode != 0:
        raise AssertionError(f"fmp {' '.join(map(str, args))} exited {done.returncode}:\n{done.stderr}")
    return done.stdout


def cli_query(db, sql):
    """Rows of `fmp db query DB SQL --format json` (arrays as nested lists)."""
    return json.loads(run_cli("db", "query", db, sql, "--format", "json"))


@pytest.fixture(scope="session")
def shard(tmp_path_factory):
    """One tabletop scene with two problems and their expert trajectories."""
    out = tmp_path_factory.mktemp("shard") / "shard.db"
    run_cli("-q", "generate", "--spec", ROOT / "scenes/specs/tabletop_clutter.json", "--scenes", 1,
            "--problems-per-scene", 2, "--seed", 1, "--out", out)
    run_cli("-q", "expert", "--db", out, "--workers", 1, "--timeout", 5)
    return out


@pytest.fixture(scope="session")
def results(tmp_path_factory):
    """A one-task held-out suite evaluated with rrtc: eval_runs and eval_results rows."""
    folder = tmp_path_factory.mktemp("results")
    suite, out = folder / "suite.db", folder / "results.db"
    run_cli("-q", "suite", "make", "--name", "py-test", "--out", suite, "--per-family", 1,
            "--family", "tabletop", "--problems-per-scene", 1)
    run_cli("-q", "eval", "--suite", suite, "--planner", "rrtc", "--results", out, "--workers", 1,
            "--time-limit", 2)
    return out
