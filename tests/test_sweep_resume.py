"""A sweep killed midway resumes: no finished trial runs twice, every trial ends up once."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from evaluation.sweep import RESULTS, ResultsLog, load_sweep, pending_trials, read_results
from tests.conftest import REPO
from tests.test_sweep import _sweep_file


def _results_ids(out: Path) -> list[str]:
    return [json.loads(line)["id"] for line in (out / RESULTS).read_text().splitlines() if line]


def _starts(out: Path) -> dict[str, int]:
    counts: dict[str, int] = {}
    for line in (out / "sweep_events.jsonl").read_text().splitlines():
        event = json.loads(line)
        if event["event"] == "trial_start":
            counts[event["id"]] = counts.get(event["id"], 0) + 1
    return counts


def test_killed_sweep_resumes_without_rerunning_finished_trials(tmp_path: Path) -> None:
    path = _sweep_file(tmp_path)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "afx", "sweep", str(path), "--out", str(out),
               "--workers", "2", "--quiet"]
    driver = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              start_new_session=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        if (out / RESULTS).is_file() and _results_ids(out):
            break
        assert driver.poll() is None, driver.stderr.read().decode()
        time.sleep(0.2)
    else:
        pytest.fail("no trial finished in 240 s")
    os.kill(driver.pid, signal.SIGKILL)  # the driver only: its workers must notice and leave
    driver.wait()
    finished_before = set(_results_ids(out))
    assert 1 <= len(finished_before) < 4
    time.sleep(1.5)  # the orphaned workers' watchdogs fire within a second

    resumed = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    ids = _results_ids(out)
    sweep = load_sweep(path, out)
    assert sorted(ids) == sorted(t.trial_id for t in sweep.trials)  # each exactly once
    starts = _starts(out)
    for trial_id in finished_before:
        assert starts[trial_id] == 1, f"finished trial {trial_id} ran again"
    for spec in sweep.trials:  # every trial directory holds one episode, complete
        events = (Path(spec.out_dir) / "events.jsonl").read_text().splitlines()
        kinds = [json.loads(e)["event"] for e in events]
        assert kinds.count("episode_start") == 1 and kinds[-1] == "episode_end"
        assert (Path(spec.out_dir) / "report.html").is_file()
    assert all(r["status"] == "ok" for r in read_results(out).values())
    # The sweep's own report and summaries.
    summary = json.loads((out / "summary.json").read_text())
    assert summary["trials"] == 4 and summary["status"] == {"ok": 4}
    assert summary["overall"]["finished"] == 4 and summary["overall"]["with_subtasks"] == 0
    assert set(summary["by_axis"]["method"]) == {"oracle", "affordx"}
    page = (out / "report.html").read_text()
    assert "Cumulative success by step" in page and "<svg" in page
    assert "4 of 4 finished trials have no sub-task outcomes" in page
    assert (out / "trials.csv").read_text().count("\n") == 5
    # The workers' output went to their log files, not the console.
    assert list((out / "logs").glob("worker-*.log"))
    assert resumed.stderr == ""  # --quiet: the driver prints nothing either
    # Nothing is left to do.
    assert pending_trials(sweep, out, ResultsLog(out)) == []
