"""Sweeps: grid expansion and ids, results that resume after a kill, failures recorded, rates."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from evaluation.aggregate import rates, row_from_run, rows_from_sweep
from evaluation.executors import run_local
from evaluation.sweep import RESULTS, load_sweep, read_results
from systems import ScenarioError
from systems.outcomes import GoalOutcome, SubTaskOutcome
from tests.conftest import REPO, SWEEP_FILES

SMOKE = REPO / "scenarios" / "smoke.yaml"
# Short trials: no camera, 0.2 s simulated (the cost is the station build and the report).
SHORT = "{simulation_duration: 0.2, cameras: {}}"


def _sweep_file(tmp_path: Path, seeds=(1, 2), methods=("oracle", "affordx"), extra: str = "") -> Path:
    values = "\n".join(f'      - {{name: "{s}", scenario_text: "{{random_seed: {s}}}"}}' for s in seeds)
    tags = {"oracle": "OraclePerception", "affordx": "AffordXPerception"}
    method_values = "\n".join(
        f'      - {{name: {m}, scenario_text: "{{perception: !{tags[m]} {{}}}}"}}' for m in methods)
    path = tmp_path / "sweep.yaml"
    path.write_text(f"""base: {SMOKE}
scenario_text: "{SHORT}"
{extra}axes:
  - name: layout
    values:
{values}
  - name: method
    values:
{method_values}
""")
    return path


def test_grid_expands_in_order_with_stable_ids(tmp_path: Path) -> None:
    first = load_sweep(_sweep_file(tmp_path), tmp_path / "out")
    assert [t.labels for t in first.trials] == [
        {"layout": "1", "method": "oracle"}, {"layout": "1", "method": "affordx"},
        {"layout": "2", "method": "oracle"}, {"layout": "2", "method": "affordx"}]
    again = load_sweep(_sweep_file(tmp_path), tmp_path / "out")
    assert [t.trial_id for t in again.trials] == [t.trial_id for t in first.trials]
    assert len({t.trial_id for t in first.trials}) == 4
    # Changing one axis value changes only the ids of the trials that use it.
    changed = load_sweep(_sweep_file(tmp_path, seeds=(1, 3)), tmp_path / "out")
    assert [t.trial_id for t in changed.trials][:2] == [t.trial_id for t in first.trials][:2]
    assert not {t.trial_id for t in changed.trials[2:]} & {t.trial_id for t in first.trials}
    assert Path(first.trials[0].out_dir) == (tmp_path / "out" / "trials" / first.trials[0].trial_id)


def test_shipped_sweeps_load() -> None:
    assert SWEEP_FILES, "scenarios/grasp_trials.yaml is missing"
    for path in SWEEP_FILES:
        sweep = load_sweep(path, Path("/nonexistent"))
        assert sweep.trials
    grasp = load_sweep(REPO / "scenarios" / "grasp_trials.yaml", Path("/nonexistent"))
    sizes = {axis.name: len(axis.values) for axis in grasp.config.axes}
    assert sizes == {"task": 6, "scene": 5, "layout": 5, "method": 3}
    assert len(grasp.trials) == 450  # the paper's 150 trials for each of three methods


@pytest.mark.parametrize("text, where", [
    ("base: smoke.yaml\naxes:\n  - name: a\n    valuez: []\n", "axes[0].valuez: unknown field"),
    ("base: nope.yaml\n", "base: no such scenario file"),
    ("base: smoke.yaml\naxes:\n  - name: a\n    values:\n      - {name: x, scenario_text: '{robot: {head_tilt_dge: 3}}'}\n",
     "axes[0].values[0]: robot.head_tilt_dge: unknown field"),
    ("base: smoke.yaml\naxes:\n  - name: a\n    values:\n      - {name: x}\n      - {name: x}\n",
     "axes[0].values[1].name"),
    ("base: smoke.yaml\naxes:\n  - name: a\n    values:\n      - {name: x, scenario_text: '{random_seed: 2}'}\n"
     "      - {name: y, scenario_text: '{random_seed: 2}'}\n", "the trials would repeat"),
])
def test_bad_sweep_files_name_the_field(tmp_path: Path, text: str, where: str) -> None:
    (tmp_path / "smoke.yaml").write_text(SMOKE.read_text())
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as error:
        load_sweep(path, tmp_path / "out")
    assert str(error.value).startswith(str(path)) and where in str(error.value)


def test_crash_and_timeout_are_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    """A trial whose layout cannot be placed fails with its error; an overrun one is stopped."""
    path = _sweep_file(tmp_path, seeds=(1,), methods=("oracle",))
    sweep = load_sweep(path, tmp_path / "out")
    good = sweep.trials[0]
    bad = type(good)(good.trial_id + "x", 1, {"layout": "bad"}, good.base, good.overrides + (
        ("test", "{objects: [{category: boxx, surface: table}]}"),), str(tmp_path / "out" / "bad"))
    slow = type(good)(good.trial_id + "y", 2, {"layout": "slow"}, good.base, good.overrides + (
        ("test", "{simulation_duration: 5000.0}"),), str(tmp_path / "out" / "slow"))
    done: dict[str, dict] = {}
    started: list[str] = []
    run_local([bad, slow, good], workers=1, on_start=lambda s: started.append(s.trial_id),
              on_done=lambda s, r: done.__setitem__(s.trial_id, r), timeout_s=15.0)
    assert started == [bad.trial_id, slow.trial_id, good.trial_id]
    assert done[bad.trial_id]["status"] == "failed"
    assert "unknown category 'boxx'" in done[bad.trial_id]["error"]
    assert done[slow.trial_id]["status"] == "failed"
    assert "timed out after 15 s" in done[slow.trial_id]["error"]
    assert done[good.trial_id]["status"] == "ok"  # in the worker that replaced the stopped one
    assert done[good.trial_id]["pid"] != done[bad.trial_id]["pid"]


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
    # Running once more finds nothing to do.
    again = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0 and len(_results_ids(out)) == 4


def _goal(perception: str, *steps: tuple[bool, bool, bool]) -> dict:
    subtasks = [SubTaskOutcome(task=f"task {k}", chosen_object="mug_1", chosen_category="mug",
                               chosen_score=0.9, reasoning=r, grasp=g, place=p,
                               success=r and g and p, attempts=1,
                               phase_times_s={"perceive": 1.0 + k, "execution": 4.0})
                for k, (r, g, p) in enumerate(steps)]
    return GoalOutcome(goal="g", perception=perception, grasp_mode="physics",
                       subtasks=subtasks).to_json()


def test_rates_are_cumulative_and_count_crashes(tmp_path: Path) -> None:
    """Trials written with the real outcome records: steps only count after earlier ones."""
    out = tmp_path / "sweep"
    out.mkdir()
    trials, records = [], []
    cases = [  # (method, status, goal)
        ("oracle", "ok", _goal("oracle", (True, True, True))),
        ("oracle", "ok", _goal("oracle", (True, False, True))),  # a place without a grasp
        ("oracle", "failed", None),                                 # crashed: fails every step
        ("noun", "ok", _goal("noun", (False, True, True))),         # wrong object, held fine
        ("noun", "ok", _goal("noun", (True, True, False), (True, True, True))),
    ]
    for k, (method, status, goal) in enumerate(cases):
        trials.append({"id": f"t{k}", "index": k, "labels": {"method": method},
                       "dir": f"trials/t{k}"})
        record = {"id": f"t{k}", "labels": {"method": method}, "status": status,
                  "error": "boom" if status == "failed" else "", "wall_time_s": 10.0}
        if goal is not None:
            record["goal"] = goal
        records.append(record)
    trials.append({"id": "t9", "index": 9, "labels": {"method": "noun"}, "dir": "trials/t9"})
    (out / "sweep.json").write_text(json.dumps({"axes": ["method"], "trials": trials}))
    (out / RESULTS).write_text("".join(json.dumps(r) + "\n" for r in records) + '{"id": "t9", "sta')
    axes, rows, stale = rows_from_sweep(out)
    assert axes == ["method"] and stale == 0
    assert [r.status for r in rows] == ["ok", "ok", "failed", "ok", "ok", "pending"]
    oracle = rates([r for r in rows if r.labels["method"] == "oracle"])
    assert oracle.finished == 3 and oracle.passed == {"reasoning": 2, "grasp": 1, "place": 1}
    noun = rates([r for r in rows if r.labels["method"] == "noun"])  # the torn t9 is pending
    assert noun.finished == 2 and noun.passed == {"reasoning": 1, "grasp": 1, "place": 0}

    from evaluation.report import write_report
    page = write_report(out).read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["by_axis"]["method"]["oracle"]["grasp_rate"] == pytest.approx(1 / 3)
    assert summary["phase_times_s"]["perceive"]["n"] == 5
    assert "33% <small>(1/3)</small>" in page and "boom" in page
    assert (out / "subtasks.csv").read_text().count("\n") == 6  # header + 5 sub-tasks


def test_run_directory_row_reads_goal_outcomes(tmp_path: Path) -> None:
    (tmp_path / "metrics.json").write_text(json.dumps(
        {"status": "ok", "wall_time_s": 3.0, "goal": _goal("affordx", (True, True, True))}))
    row = row_from_run(tmp_path)
    assert row.passed("place") and row.goal.perception == "affordx"
