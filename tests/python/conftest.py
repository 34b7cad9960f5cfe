"""Shared set-up of the Python module's tests: the mrid binary to compare
with (MRID_BINARY) and the source tree's fixtures (MRID_SOURCE_DIR), as
tests/python/run_pytest.sh passes them."""
import json
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("MRID_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("MRID_BINARY", str(SOURCE / "build" / "src" / "mrid"))


def run_cli(*args):
    """Runs the mrid command; fails the test with its stderr when it fails."""
    done = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, f"mrid {' '.join(map(str, args))}: {done.stderr}"
    return done


def read_json(path):
    with open(path) as f:
        return json.load(f)


@pytest.fixture(scope="session")
def source():
    return SOURCE


@pytest.fixture(scope="session")
def bench_cli_fit(tmp_path_factory):
    """`mrid fit fixtures/bench` (the thesis model), its output folder."""
    out = tmp_path_factory.mktemp("bench-cli")
    run_cli("fit", SOURCE / "fixtures" / "bench", "-o", out, "--no-report", "-q")
    return out
