"""Sweeps: grid expansion and ids, results that resume after a kill, failures recorded, rates."""

from __future__ import annotations

import json
import multiprocessing as mp
import threading
from pathlib import Path

import pytest

from evaluation.aggregate import rates, row_from_run, rows_from_sweep
from evaluation.executors import run_local
from evaluation.sweep import RESULTS, ResultsLog, load_sweep, pending_trials, read_results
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


def test_crash_death_and_timeout_are_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    """A trial whose layout cannot be placed fails with its error; a worker killed mid-trial
    (as by a segfault) and a trial over the timeout are recorded; the next trials still run."""
    path = _sweep_file(tmp_path, seeds=(1,), methods=("oracle",))
    good = load_sweep(path, tmp_path / "out").trials[0]

    def variant(suffix: str, text: str):
        return type(good)(good.trial_id + suffix, 1, {"layout": suffix}, good.base,
                          good.overrides + (("test", text),), str(tmp_path / "out" / suffix))

    bad = variant("bad", "{objects: [{category: boxx, surface: table}]}")
    victim = variant("victim", "{simulation_duration: 5000.0}")
    slow = variant("slow", "{simulation_duration: 5000.0}")
    done: dict[str, dict] = {}
    started: list[str] = []

    def on_start(spec) -> None:
        started.append(spec.trial_id)
        if spec is victim:  # kill the worker that runs it, 2 s in
            children = mp.active_children()
            threading.Timer(2.0, lambda: [c.kill() for c in children]).start()

    run_local([bad, victim, slow, good], workers=1, on_start=on_start,
              on_done=lambda s, r: done.__setitem__(s.trial_id, r), timeout_s=12.0)
    assert started == [bad.trial_id, victim.trial_id, slow.trial_id, good.trial_id]
    assert done[bad.trial_id]["status"] == "failed"
    assert "unknown category 'boxx'" in done[bad.trial_id]["error"]
    assert "Traceback" not in done[bad.trial_id]["error"]  # one line; the traceback is apart
    assert done[victim.trial_id]["error"] == "worker process died (exit code -9)"  # no log_dir
    assert "timed out after 12 s" in done[slow.trial_id]["error"]
    assert not (tmp_path / "out" / "slow" / "trial.json").exists()  # stopped before its end
    assert done[good.trial_id]["status"] == "ok"  # in a worker that replaced a stopped one
    assert done[good.trial_id]["pid"] != done[bad.trial_id]["pid"]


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
    # over sub-tasks: the noun trial whose second sub-task was placed counts it, though the
    # trial failed; the crashed oracle trial has no sub-tasks to count
    by_subtask = summary["by_subtask"]
    assert by_subtask["noun"]["task 0"] == {
        "subtasks": 2, "reasoning_passed": 1, "grasp_passed": 1, "place_passed": 0,
        "reasoning_rate": 0.5, "grasp_rate": 0.5, "place_rate": 0.0}
    assert by_subtask["noun"]["task 1"]["place_passed"] == 1
    assert by_subtask["oracle"]["task 0"]["subtasks"] == 2
    assert by_subtask["oracle"]["task 0"]["grasp_passed"] == 1
    assert "by sub-task" in page and "50% <small>(1)</small>" in page


def test_run_directory_row_reads_goal_outcomes(tmp_path: Path) -> None:
    (tmp_path / "metrics.json").write_text(json.dumps(
        {"status": "ok", "wall_time_s": 3.0, "goal": _goal("affordx", (True, True, True))}))
    row = row_from_run(tmp_path)
    assert row.passed("place") and row.goal.perception == "affordx"


def test_cli_bad_options_are_one_line_errors(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from afx.main import app

    runner = CliRunner()
    path = _sweep_file(tmp_path)
    result = runner.invoke(app, ["sweep", str(path), "--out", str(tmp_path / "o"),
                                 "--only", "method=gpt4"])
    assert result.exit_code == 2 and "--only method=gpt4" in result.output
    result = runner.invoke(app, ["sweep", str(path), "--out", str(tmp_path / "o"),
                                 "--executor", "slurm"])
    assert result.exit_code == 2 and "unknown executor 'slurm'" in result.output
    result = runner.invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 2 and "neither a sweep directory" in result.output
    (tmp_path / "metrics.json").write_text(json.dumps({"status": "ok"}))
    result = runner.invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 0 and (tmp_path / "report.html").is_file()
    assert (tmp_path / "summary.json").is_file() and (tmp_path / "subtasks.csv").is_file()


def test_retry_failed_reruns_only_failed_trials_and_the_latest_record_wins(tmp_path: Path) -> None:
    sweep = load_sweep(_sweep_file(tmp_path), tmp_path / "out")
    out = tmp_path / "out"
    log = ResultsLog(out)
    first, second = sweep.trials[0], sweep.trials[1]
    log.append({"id": first.trial_id, "status": "ok"})
    log.append({"id": second.trial_id, "status": "failed", "error": "boom"})
    assert [t.trial_id for t in pending_trials(sweep, out, log)] == [
        t.trial_id for t in sweep.trials[2:]]
    again = pending_trials(sweep, out, log, retry_failed=True)
    assert [t.trial_id for t in again] == [second.trial_id] + [t.trial_id for t in sweep.trials[2:]]
    log.append({"id": second.trial_id, "status": "ok"})
    assert read_results(out)[second.trial_id]["status"] == "ok"
