"""Shared fixtures: one small simulated bump run (fewer training scans and test swipes than the paper's, so
the suite takes seconds) written to disk, its map, and the CLI to compare against."""
import os
import pathlib
import subprocess

import pytest

import hapticloc


def cli():
    path = os.environ.get("HAPTICLOC_CLI")
    if not path:
        here = pathlib.Path(__file__).resolve().parents[2]
        path = str(here / "build" / "hapticloc")
    if not os.path.exists(path):
        pytest.fail(f"the hapticloc CLI is not built ({path}); set HAPTICLOC_CLI")
    return path


def run_cli(*args):
    r = subprocess.run([cli(), *map(str, args)], capture_output=True, text=True,
                       env={**os.environ, "HAPTICLOC_PROGRESS": "never"})
    assert r.returncode == 0, r.stderr
    return r


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory):
    """simulate (CLI) -> train (CLI): a small bump run on disk."""
    d = tmp_path_factory.mktemp("bump")
    run_cli("simulate", "--feature", "bump", "--seed", 4, "--out", d, "--train-scans", 2)
    run_cli("train", "--corpus", d / "train.csv", "--out", d / "map.hlmap")
    return d


@pytest.fixture(scope="session")
def bump_map(run_dir):
    return hapticloc.load_map(str(run_dir / "map.hlmap"))


@pytest.fixture(scope="session")
def test_log(run_dir):
    return hapticloc.read_corpus(str(run_dir / "test.csv"))
