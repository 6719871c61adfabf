"""The planning benchmark runs with one command and writes its figures (slow: renders)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import REPO


@pytest.mark.slow
def test_planning_benchmark_runs_and_reports(tmp_path) -> None:
    out = tmp_path / "planning.json"
    completed = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "planning.py"), "--problems", "3", "--seed",
         "7", "--json", str(out), "--quiet"],
        capture_output=True, text=True, timeout=600, cwd=REPO)
    assert completed.returncode == 0, completed.stderr[-2000:]
    report = json.loads(out.read_text())
    summary = report["summary"]
    assert summary["problems"] == 3 and len(report["problems"]) == 3
    for key in ("grasp_found_rate", "collision_free_rate", "toppra_per_trajectory_s",
                "max_limit_violation", "phases_s"):
        assert key in summary
    assert all(p["outcome"] != "error" for p in report["problems"])
    assert summary["trajectories_collision_free"] == summary["trajectories"]
    assert summary["max_limit_violation"] <= 0.01
    assert all(1 <= p["views"] <= 3 for p in report["problems"]
               if p["outcome"] not in ("no_room", "no_standoff"))
    # A run split over seed ranges is summarised again from its --json outputs.
    merged = tmp_path / "merged.json"
    again = _benchmark("--merge", str(out), "--json", str(merged))
    assert again.returncode == 0, again.stderr[-2000:]
    assert json.loads(merged.read_text())["summary"]["grasp_found_rate"] == \
        summary["grasp_found_rate"]
    twice = _benchmark("--merge", str(out), str(out))
    assert twice.returncode != 0 and "share seeds" in twice.stderr


def _benchmark(*args: str) -> subprocess.CompletedProcess:
    """The benchmark command with ``args`` (quick ones: merges and argument errors)."""
    return subprocess.run([sys.executable, str(REPO / "benchmarks" / "planning.py"), *args],
                          capture_output=True, text=True, timeout=120, cwd=REPO)


def test_bad_problem_count_is_a_clear_error() -> None:
    completed = _benchmark("--problems", "0")
    assert completed.returncode == 2
    assert "--problems must be >= 1" in completed.stderr


def test_bad_seed_list_is_a_clear_error() -> None:
    completed = _benchmark("--seeds", "3,x")
    assert completed.returncode == 2
    assert "--seeds" in completed.stderr
