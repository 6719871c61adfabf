"""``afx report DIR``: one self-contained page for a sweep directory or a run directory.

A sweep report is computed from sweep.json, results.jsonl and the trials' metrics: cumulative
success by step per method (the paper's bar chart), tables per method, per task and per any
other axis, time per phase, and the failed trials with their errors and links to their own
reports. summary.json, trials.csv and subtasks.csv are written beside it.
"""

from __future__ import annotations

import html
from pathlib import Path

from evaluation.aggregate import (
    Rates, TrialRow, grouped, is_sweep_dir, phase_times, rates, rows_from_sweep, subtask_rates,
    write_summaries,
)
from evaluation.report_charts import phase_bars, step_bars
from evaluation.run_report import _STYLE, write_run_report
from systems.outcomes import STEPS

METHOD_AXIS = "method"


def write_report(path: Path) -> Path:
    """report.html for a sweep (``sweep.json``) or a run (``metrics.json``) directory."""
    path = Path(path)
    if is_sweep_dir(path):
        return write_sweep_report(path)
    if (path / "metrics.json").is_file():
        return write_run_report(path)
    raise FileNotFoundError(f"{path}: neither a sweep directory (sweep.json) nor a run "
                            "directory (metrics.json)")


def _pct(rate: float | None) -> str:
    return "—" if rate is None else f"{100 * rate:.0f}%"


def _rates_cells(r: Rates) -> str:
    steps = "".join(f"<td>{_pct(r.rate(s))} <small>({r.passed[s]}/{r.finished})</small></td>"
                    for s in STEPS)
    mean = f"{r.wall_time_s / r.finished:.1f}" if r.finished else "—"
    return (f"<td>{r.finished}</td>{steps}<td>{r.failed_runs}</td>"
            f"<td>{r.finished - r.with_subtasks}</td><td>{mean}</td>")


_RATES_HEAD = ("<th>finished</th>" + "".join(f"<th>{s}</th>" for s in STEPS)
               + "<th>crashed</th><th>no sub-tasks</th><th>mean wall (s)</th>")


def _axis_table(rows: list[TrialRow], axis: str) -> str:
    lines = "".join(f"<tr><td>{html.escape(key[0])}</td>{_rates_cells(r)}</tr>"
                    for key, r in grouped(rows, axis).items())
    return f"<table><tr><th>{html.escape(axis)}</th>{_RATES_HEAD}</tr>{lines}</table>"


def _cross_table(rows: list[TrialRow], axis: str, methods: list[str]) -> str:
    """Rows: the axis's values; columns: per method, reasoning / grasp / place."""
    table = grouped(rows, axis, METHOD_AXIS)
    values = list(dict.fromkeys(key[0] for key in table))
    head = "".join(f'<th colspan="{len(STEPS)}">{html.escape(m)}</th>' for m in methods)
    sub = "".join(f"<th>{s}</th>" for _ in methods for s in STEPS)
    lines = []
    for value in values:
        cells = "".join(f"<td>{_pct(table[(value, m)].rate(s)) if (value, m) in table else '—'}</td>"
                        for m in methods for s in STEPS)
        lines.append(f"<tr><td>{html.escape(value)}</td>{cells}</tr>")
    return (f"<table><tr><th rowspan=2>{html.escape(axis)}</th>{head}</tr><tr>{sub}</tr>"
            f"{''.join(lines)}</table>")


def _subtask_table(rows: list[TrialRow], methods: list[str]) -> str:
    """Rows: the sub-tasks; columns: per method (or all trials), how many were attempted and
    the cumulative reasoning / grasp / place rates over them."""
    axis = METHOD_AXIS if methods else ""
    table = subtask_rates(rows, axis)
    if not table:
        return "<p>No sub-task outcomes yet.</p>"
    groups = methods or [""]
    tasks = list(dict.fromkeys(task for _, task in table))
    head = "".join(f'<th colspan="{len(STEPS) + 1}">{html.escape(m or "all trials")}</th>'
                   for m in groups)
    sub = "".join("<th>n</th>" + "".join(f"<th>{s}</th>" for s in STEPS) for _ in groups)
    lines = []
    for task in tasks:
        cells = ""
        for group in groups:
            entry = table.get((group, task))
            cells += (f"<td>{entry.subtasks}</td>" + "".join(
                f"<td>{_pct(entry.rate(s))} <small>({entry.passed[s]})</small></td>" for s in STEPS)
                if entry else "<td>0</td>" + "<td>—</td>" * len(STEPS))
        lines.append(f"<tr><td>{html.escape(task)}</td>{cells}</tr>")
    return (f"<table><tr><th rowspan=2>sub-task</th>{head}</tr><tr>{sub}</tr>"
            f"{''.join(lines)}</table>")


def _failures(rows: list[TrialRow]) -> str:
    bad = [r for r in rows if r.status == "failed" or (r.finished and not r.subtasks)
           or any(not s.success for s in r.subtasks)]
    if not bad:
        return "<p>Every finished trial succeeded.</p>"
    lines = []
    for row in bad[:200]:
        labels = ", ".join(f"{k}={v}" for k, v in row.labels.items())
        why = row.error or "; ".join(f"{s.task}: {s.failure or 'failed'}" for s in row.subtasks
                                     if not s.success) or "no sub-task outcomes"
        link = f'<a href="{html.escape(row.path)}/report.html">{html.escape(row.trial_id)}</a>'
        lines.append(f"<tr><td>{link}</td><td>{html.escape(labels)}</td>"
                     f"<td>{html.escape(row.status)}</td><td>{html.escape(why)}</td></tr>")
    more = f"<p>… and {len(bad) - 200} more (trials.csv).</p>" if len(bad) > 200 else ""
    return ("<table><tr><th>trial</th><th>labels</th><th>status</th><th>why</th></tr>"
            f"{''.join(lines)}</table>{more}")


def write_sweep_report(sweep_dir: Path) -> Path:
    """Write ``sweep_dir/report.html`` with summary.json and CSVs; return the page's path."""
    sweep_dir = Path(sweep_dir)
    axes, rows, stale = rows_from_sweep(sweep_dir)
    data = write_summaries(sweep_dir, axes, rows, stale)
    finished = [r for r in rows if r.finished]
    methods = list(dict.fromkeys(r.labels.get(METHOD_AXIS, "") for r in rows)) \
        if METHOD_AXIS in axes else []
    if methods:
        by_method = grouped(rows, METHOD_AXIS)
        bars = {m: {s: by_method[(m,)].rate(s) for s in STEPS} for m in methods}
        phases = {m: {p: v["mean_s"] for p, v in phase_times(
            [r for r in rows if r.labels.get(METHOD_AXIS) == m]).items()} for m in methods}
    else:
        overall = rates(rows)
        bars = {"all trials": {s: overall.rate(s) for s in STEPS}}
        phases = {"all trials": {p: v["mean_s"] for p, v in phase_times(rows).items()}}
    phases = {k: v for k, v in phases.items() if v}
    chart = step_bars(bars, "cumulative success by step")
    phase_chart = phase_bars(phases, "time per phase") if phases else \
        "<p>No phase times recorded (no sub-task outcomes yet).</p>"
    no_goal = sum(1 for r in finished if not r.subtasks)
    note = (f"<p><b>{no_goal} of {len(finished)} finished trials have no sub-task outcomes</b> "
            "(crashed, or ran without the task executor); they count as failures at every "
            "step.</p>") if no_goal else ""
    status = data["status"]
    axis_tables = "".join(f"<h3>by {html.escape(a)}</h3>{_axis_table(rows, a)}" for a in axes)
    cross = "".join(f"<h3>{html.escape(a)} x method</h3>{_cross_table(rows, a, methods)}"
                    for a in axes if a != METHOD_AXIS) if methods else ""
    total_wall = sum(r.wall_time_s for r in finished)
    page = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>afx sweep report — {html.escape(sweep_dir.name)}</title>
<style>{_STYLE}</style></head><body>
<h1>Sweep report: {html.escape(sweep_dir.name)}</h1>
<table>
<tr><th>trials</th><td>{len(rows)} ({' x '.join(html.escape(a) for a in axes)})</td></tr>
<tr><th>finished</th><td>{len(finished)} (ok {status.get('ok', 0)}, crashed {status.get('failed', 0)}); pending {status.get('pending', 0)}</td></tr>
<tr><th>goal success</th><td>{data['goal_success']} of {len(finished)}</td></tr>
<tr><th>trial wall time</th><td>{total_wall:.0f} s in all, {total_wall / max(1, len(finished)):.1f} s per trial</td></tr>
</table>
{note}
<h2>Cumulative success by step</h2>
<p>A trial passes a step when every sub-task passed it and all earlier steps
(reasoning &rarr; grasp &rarr; place), over finished trials.</p>
<div class="chart">{chart}</div>
<h2>Tables</h2>
<h3>by sub-task</h3>
<p>Over sub-tasks, not trials (a trial of five sub-tasks passes a step only when all five
do): how often each sub-task got past each step.</p>
{_subtask_table(rows, methods)}
{axis_tables}{cross}
<h2>Time per phase</h2>
<div class="chart">{phase_chart}</div>
<h2>Trials that did not succeed</h2>
{_failures(rows)}
<p>Files beside this page: summary.json, trials.csv, subtasks.csv, results.jsonl; each
trial's run directory and report under trials/.</p>
</body></html>
"""
    path = sweep_dir / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
