"""Success rates and timings from run directories and sweep results, the way the paper counts.

The paper's steps are cumulative: a trial passes "grasp" only when it also passed
"reasoning", and "place" only after both. A trial passes a step when it has sub-task records
and every sub-task passed that step and the ones before it. A finished trial that has no
sub-task record (it crashed, timed out, or ran no executor) fails every step and is counted
as such: rates never leave out the hard cases.
"""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from evaluation.sweep import RESULTS, SWEEP_JSON, read_results
from systems.outcomes import PHASES, STEPS, GoalOutcome, SubTaskOutcome


@dataclass
class TrialRow:
    """One trial (or one run directory) as the tables see it."""

    trial_id: str
    labels: dict[str, str]
    status: str  # "ok", "failed" or "pending"
    error: str = ""
    wall_time_s: float = 0.0
    goal: GoalOutcome | None = None
    path: str = ""  # run directory, relative to the report

    @property
    def finished(self) -> bool:
        return self.status != "pending"

    @property
    def subtasks(self) -> list[SubTaskOutcome]:
        return self.goal.subtasks if self.goal is not None else []

    def passed(self, step: str) -> bool:
        """Cumulative: this step and every earlier one, for every sub-task."""
        upto = STEPS[: STEPS.index(step) + 1]
        return bool(self.subtasks) and all(all(getattr(s, k) for k in upto) for s in self.subtasks)


def cumulative(subtask: SubTaskOutcome) -> dict[str, bool]:
    """A sub-task's steps counted cumulatively (a grasp without reasoning is no grasp)."""
    out, ok = {}, True
    for step in STEPS:
        ok = ok and bool(getattr(subtask, step))
        out[step] = ok
    return out


def row_from_run(run_dir: Path, trial_id: str = "", labels: dict[str, str] | None = None) -> TrialRow:
    """A run directory's metrics.json as a row (``goal`` absent: no sub-tasks)."""
    metrics = json.loads((Path(run_dir) / "metrics.json").read_text(encoding="utf-8"))
    goal = metrics.get("goal")
    return TrialRow(trial_id or Path(run_dir).name, labels or {}, metrics.get("status", "failed"),
                    metrics.get("error", ""), float(metrics.get("wall_time_s", 0.0)),
                    GoalOutcome.from_json(goal) if isinstance(goal, dict) else None, ".")


def rows_from_sweep(sweep_dir: Path) -> tuple[list[str], list[TrialRow], int]:
    """(axis names, one row per trial of the grid, records no longer in the grid)."""
    sweep_dir = Path(sweep_dir)
    spec = json.loads((sweep_dir / SWEEP_JSON).read_text(encoding="utf-8"))
    records = read_results(sweep_dir)
    rows = []
    for trial in spec["trials"]:
        record = records.get(trial["id"])
        if record is None:
            rows.append(TrialRow(trial["id"], trial["labels"], "pending", path=trial["dir"]))
            continue
        goal = record.get("goal")
        rows.append(TrialRow(trial["id"], trial["labels"], record.get("status", "failed"),
                             record.get("error", ""), float(record.get("wall_time_s", 0.0)),
                             GoalOutcome.from_json(goal) if isinstance(goal, dict) else None,
                             trial["dir"]))
    stale = len(set(records) - {t["id"] for t in spec["trials"]})
    return spec["axes"], rows, stale


def is_sweep_dir(path: Path) -> bool:
    return (Path(path) / SWEEP_JSON).is_file() or (Path(path) / RESULTS).is_file()


# --------------------------------------------------------------------------- rates and tables
@dataclass
class Rates:
    """Cumulative step success over finished trials."""

    finished: int = 0
    with_subtasks: int = 0
    passed: dict[str, int] = field(default_factory=lambda: {s: 0 for s in STEPS})
    failed_runs: int = 0
    wall_time_s: float = 0.0

    def rate(self, step: str) -> float | None:
        return self.passed[step] / self.finished if self.finished else None

    def to_json(self) -> dict[str, Any]:
        return {"finished": self.finished, "with_subtasks": self.with_subtasks,
                "failed_runs": self.failed_runs,
                "mean_wall_time_s": self.wall_time_s / self.finished if self.finished else None,
                **{f"{s}_passed": self.passed[s] for s in STEPS},
                **{f"{s}_rate": self.rate(s) for s in STEPS}}


def rates(rows: Iterable[TrialRow]) -> Rates:
    out = Rates()
    for row in rows:
        if not row.finished:
            continue
        out.finished += 1
        out.with_subtasks += bool(row.subtasks)
        out.failed_runs += row.status != "ok"
        out.wall_time_s += row.wall_time_s
        for step in STEPS:
            out.passed[step] += row.passed(step)
    return out


@dataclass
class SubTaskRates:
    """Cumulative step success over sub-tasks (not trials): what a per-sub-task target, such
    as "every sub-task in 70 % of seeds", is read from. Trials without sub-task records are
    not in it (the trial tables count them)."""

    subtasks: int = 0
    passed: dict[str, int] = field(default_factory=lambda: {s: 0 for s in STEPS})

    def rate(self, step: str) -> float | None:
        return self.passed[step] / self.subtasks if self.subtasks else None

    def to_json(self) -> dict[str, Any]:
        return {"subtasks": self.subtasks, **{f"{s}_passed": self.passed[s] for s in STEPS},
                **{f"{s}_rate": self.rate(s) for s in STEPS}}


def subtask_rates(rows: Iterable[TrialRow], axis: str = "") -> dict[tuple[str, str], SubTaskRates]:
    """Rates per (the row's ``axis`` label, or "" without one; sub-task), in first-seen order."""
    out: dict[tuple[str, str], SubTaskRates] = {}
    for row in rows:
        for subtask in row.subtasks:
            entry = out.setdefault((row.labels.get(axis, "") if axis else "", subtask.task),
                                   SubTaskRates())
            entry.subtasks += 1
            for step, ok in cumulative(subtask).items():
                entry.passed[step] += ok
    return out


def grouped(rows: list[TrialRow], *axes: str) -> dict[tuple[str, ...], Rates]:
    """Rates per combination of the given axes' values, in first-seen order."""
    groups: dict[tuple[str, ...], list[TrialRow]] = defaultdict(list)
    for row in rows:
        groups[tuple(row.labels.get(a, "") for a in axes)].append(row)
    return {key: rates(members) for key, members in groups.items()}


def phase_times(rows: Iterable[TrialRow]) -> dict[str, dict[str, float]]:
    """Mean and total wall seconds per executor phase over every sub-task of the rows."""
    totals: dict[str, list[float]] = defaultdict(list)
    for row in rows:
        for subtask in row.subtasks:
            for phase, seconds in subtask.phase_times_s.items():
                if isinstance(seconds, (int, float)) and math.isfinite(seconds):
                    totals[phase].append(float(seconds))
    order = list(PHASES) + sorted(set(totals) - set(PHASES))
    return {p: {"mean_s": sum(totals[p]) / len(totals[p]), "total_s": sum(totals[p]),
                "n": len(totals[p])} for p in order if totals.get(p)}


def subtask_rows(rows: Iterable[TrialRow]) -> list[dict[str, Any]]:
    """One flat dict per sub-task (for CSV), with the trial's labels and cumulative steps."""
    out = []
    for row in rows:
        for k, subtask in enumerate(row.subtasks):
            steps = cumulative(subtask)
            out.append({"trial": row.trial_id, **row.labels, "subtask": k, "task": subtask.task,
                        "chosen_object": subtask.chosen_object,
                        "chosen_category": subtask.chosen_category,
                        "chosen_score": subtask.chosen_score,
                        **{s: steps[s] for s in STEPS}, "success": subtask.success,
                        "attempts": subtask.attempts, "failure": subtask.failure,
                        **{f"{p}_s": subtask.phase_times_s.get(p, "") for p in PHASES}})
    return out


def summary(axes: list[str], rows: list[TrialRow], stale: int = 0) -> dict[str, Any]:
    """Everything the report shows, as plain JSON (summary.json)."""
    statuses = defaultdict(int)
    for row in rows:
        statuses[row.status] += 1
    return {
        "axes": axes,
        "trials": len(rows),
        "status": dict(statuses),
        "stale_records": stale,
        "overall": rates(rows).to_json(),
        "by_axis": {axis: {key[0]: r.to_json() for key, r in grouped(rows, axis).items()}
                    for axis in axes},
        "by_subtask": _by_subtask_json(rows, "method" if "method" in axes else ""),
        "phase_times_s": phase_times(rows),
        "goal_success": sum(bool(r.goal and r.goal.success) for r in rows),
    }


def _by_subtask_json(rows: list[TrialRow], axis: str) -> dict[str, dict[str, Any]]:
    """{method (or "all trials"): {sub-task: its SubTaskRates as JSON}}."""
    out: dict[str, dict[str, Any]] = {}
    for (group, task), entry in subtask_rates(rows, axis).items():
        out.setdefault(group or "all trials", {})[task] = entry.to_json()
    return out


def _write_csv(path: Path, records: list[dict[str, Any]]) -> Path:
    keys: list[str] = []
    for record in records:
        keys += [k for k in record if k not in keys]
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys)
        writer.writeheader()
        writer.writerows(records)
    return path


def write_summaries(out_dir: Path, axes: list[str], rows: list[TrialRow],
                    stale: int = 0) -> dict[str, Any]:
    """summary.json, trials.csv and subtasks.csv beside the report; returns the summary."""
    out_dir = Path(out_dir)
    data = summary(axes, rows, stale)
    (out_dir / "summary.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    trials = [{"trial": r.trial_id, **r.labels, "status": r.status, "error": r.error,
               "wall_time_s": r.wall_time_s, "subtasks": len(r.subtasks),
               **{s: r.passed(s) for s in STEPS},
               "goal_success": bool(r.goal and r.goal.success), "dir": r.path} for r in rows]
    _write_csv(out_dir / "trials.csv", trials)
    _write_csv(out_dir / "subtasks.csv", subtask_rows(rows))
    return data
