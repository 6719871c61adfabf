"""report.html for one run directory, computed only from the files in it.

The page is self-contained (images inlined as base64) so it can be mailed or attached to a
paper review as one file.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from evaluation.aggregate import cumulative, row_from_run, write_summaries
from evaluation.decision_overlays import decisions, overlay_png
from evaluation.report_charts import joint_plots, phase_bars, step_bars, topdown_map
from systems.outcomes import PHASES, STEPS
from systems.run_directory import LABEL_EMPTY, label_to_rgb

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; max-width: 1400px; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table { border-collapse: collapse; } td, th { padding: 3px 10px; border-bottom: 1px solid #ddd;
text-align: left; } th { background: #f4f4f4; }
.frames { display: grid; grid-template-columns: repeat(3, 1fr); gap: 8px; }
.frames figure { margin: 0; } .frames img { width: 100%; border: 1px solid #ccc; }
figcaption { font-size: 0.85em; color: #555; }
.swatch { display: inline-block; width: 1em; height: 1em; vertical-align: middle;
border: 1px solid #999; margin-right: 4px; }
.failed { color: #b00; font-weight: bold; } .ok { color: #070; font-weight: bold; }
pre { background: #f7f7f7; padding: 1em; overflow-x: auto; font-size: 0.85em; }
.chart svg { max-width: 100%; height: auto; }
.replay { width: 100%; height: 560px; border: 1px solid #ccc; }
.yes { color: #070; } .no { color: #b00; }
"""

# Event fields that may name an image the executor saved (an Afford-X overlay at a decision).
_IMAGE_FIELDS = ("overlay", "overlay_image", "image")


def _img(path: Path) -> str:
    return _img_bytes(path.read_bytes(), path.name)


def _img_bytes(png: bytes, alt: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(alt)}">'


def _rows(pairs: list[tuple[str, str]]) -> str:
    return "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in pairs)


def _visible_labels(run_dir: Path, frames: list[dict]) -> dict[int, int]:
    """Pixel count per label id in the last saved frame of each camera."""
    counts: dict[int, int] = {}
    last: dict[str, dict] = {}
    for frame in frames:
        last[frame["camera"]] = frame
    for frame in last.values():
        raw = run_dir / frame["raw"]
        if not raw.is_file():
            continue
        label = np.load(raw)["label"]
        ids, n = np.unique(label, return_counts=True)
        for i, c in zip(ids.tolist(), n.tolist()):
            if i != LABEL_EMPTY:
                counts[i] = counts.get(i, 0) + c
    return counts


def _legend(labels: dict[str, dict], visible: dict[int, int]) -> str:
    rows = []
    for label_id, pixels in sorted(visible.items(), key=lambda kv: -kv[1]):
        info = labels.get(str(label_id), {"kind": "?", "name": "?", "category": ""})
        r, g, b = label_to_rgb(np.array([[label_id]], dtype=np.int16))[0, 0]
        rows.append(
            f'<tr><td><span class="swatch" style="background:rgb({r},{g},{b})"></span>{label_id}'
            f"</td><td>{html.escape(info['kind'])}</td><td>{html.escape(info['name'])}</td>"
            f"<td>{html.escape(info.get('category', ''))}</td><td>{pixels}</td></tr>"
        )
    return ("<table><tr><th>label</th><th>kind</th><th>name</th><th>category</th>"
            "<th>pixels</th></tr>" + "".join(rows) + "</table>")


def _read_json(path: Path):
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


def _events(run_dir: Path) -> list[dict]:
    path = run_dir / "events.jsonl"
    if not path.is_file():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            event = json.loads(line)
        except json.JSONDecodeError:  # a torn last line of a killed run
            continue
        if isinstance(event, dict):
            out.append(event)
    return out


def _mark(value: bool) -> str:
    return '<span class="yes">yes</span>' if value else '<span class="no">no</span>'


def _goal_section(metrics: dict, run_dir: Path) -> str:
    """Sub-task outcomes, cumulative success by step and time per phase."""
    row = row_from_run(run_dir)
    if row.goal is None:
        return "<p>No sub-task outcomes in metrics.json (this run had no task executor).</p>"
    goal = row.goal
    lines = []
    for subtask in goal.subtasks:
        steps = cumulative(subtask)
        times = "".join(f"<td>{subtask.phase_times_s.get(p, 0.0):.1f}</td>" for p in PHASES)
        lines.append(
            f"<tr><td>{html.escape(subtask.task)}</td><td>{html.escape(subtask.chosen_object)}"
            f"</td><td>{html.escape(subtask.chosen_category)}</td><td>{subtask.chosen_score:.2f}</td>"
            + "".join(f"<td>{_mark(steps[s])}</td>" for s in STEPS)
            + f"<td>{subtask.attempts}</td><td>{html.escape(subtask.failure)}</td>{times}</tr>")
    head = ("<tr><th>sub-task</th><th>object</th><th>category</th><th>score</th>"
            + "".join(f"<th>{s}</th>" for s in STEPS) + "<th>attempts</th><th>failure</th>"
            + "".join(f"<th>{p} (s)</th>" for p in PHASES) + "</tr>")
    n = len(goal.subtasks)
    shares = {s: (sum(cumulative(t)[s] for t in goal.subtasks) / n if n else None) for s in STEPS}
    phases = {p: sum(t.phase_times_s.get(p, 0.0) for t in goal.subtasks) / n for p in PHASES} if n else {}
    charts = step_bars({goal.perception or "this run": shares}, "sub-tasks passing each step")
    if phases and any(phases.values()):
        charts += phase_bars({goal.perception or "this run": phases}, "time per phase")
    return (f"<p>Goal <b>{html.escape(goal.goal)}</b>: {'succeeded' if goal.success else 'not achieved'}"
            f" ({sum(t.success for t in goal.subtasks)} of {n} sub-tasks); perception "
            f"{html.escape(goal.perception)}, grasp mode {html.escape(goal.grasp_mode)}.</p>"
            f"<table>{head}{''.join(lines)}</table><div class=\"chart\">{charts}</div>")


def _perception_figures(run_dir: Path, events: list[dict], labels: dict[str, dict]) -> list[str]:
    """One picture per perception step: candidates outlined with their scores."""
    label_ids = {info.get("name", ""): int(k) for k, info in labels.items()
                 if info.get("kind") == "object"}
    figures = []
    for decision in decisions(events):
        png = overlay_png(run_dir, decision, label_ids)
        event = decision.event
        detections = [d for d in event.get("detections", []) if isinstance(d, dict)]
        caption = (f"t = {event.get('sim_time', 0):.1f} s, {event.get('task', '')}: "
                   f"{len(detections)} detections, {len(decision.candidates)} candidates above "
                   f"the threshold" + (f"; chose {decision.chosen}" if decision.chosen else ""))
        cells = "".join(
            f"<tr><td>{html.escape(str(c.get('object', '')))}</td>"
            f"<td>{html.escape(str(c.get('category', '')))}</td>"
            f"<td>{float(c.get('score', 0.0)):.2f}</td></tr>" for c in decision.candidates[:8])
        table = (f"<table><tr><th>candidate</th><th>category</th><th>score</th></tr>{cells}"
                 "</table>") if cells else ""
        picture = _img_bytes(png, f"decision at {event.get('sim_time', 0)}") if png else ""
        figures.append(f"<figure>{picture}<figcaption>{html.escape(caption)}</figcaption>"
                       f"{table}</figure>")
    return figures


def _decisions_section(run_dir: Path, events: list[dict], labels: dict[str, dict]) -> str:
    """Each perception step (candidates, scores, the choice) and every saved overlay image."""
    figures = _perception_figures(run_dir, events, labels)
    shown: set[str] = set()
    for event in events:
        for key in _IMAGE_FIELDS:
            name = event.get(key)
            if not isinstance(name, str) or not name.endswith(".png") or name in shown:
                continue
            path = (run_dir / name).resolve()
            if run_dir.resolve() not in path.parents or not path.is_file():
                continue
            shown.add(name)
            caption = ", ".join(f"{k} {event[k]}" for k in ("event", "task", "chosen_object",
                                                               "chosen_score", "score", "time")
                                if k in event and not isinstance(event[k], (dict, list)))
            detections = event.get("detections")
            table = ""
            if isinstance(detections, list) and detections:
                cells = "".join(
                    f"<tr><td>{html.escape(str(d.get('name', d.get('category', ''))))}</td>"
                    f"<td>{html.escape(str(d.get('category', '')))}</td>"
                    f"<td>{float(d.get('score', 0.0)):.2f}</td></tr>"
                    for d in detections[:8] if isinstance(d, dict))
                table = f"<table><tr><th>object</th><th>category</th><th>score</th></tr>{cells}</table>"
            figures.append(f"<figure>{_img(path)}<figcaption>{html.escape(caption)}</figcaption>"
                           f"{table}</figure>")
    for path in sorted(run_dir.glob("images/*overlay*.png")):
        name = str(path.relative_to(run_dir))
        if name not in shown:
            figures.append(f"<figure>{_img(path)}<figcaption>{html.escape(path.name)}"
                           "</figcaption></figure>")
    if not figures:
        return "<p>No perception decisions in this run.</p>"
    return ("<p>Head-camera frame of each decision; outlined: the objects above the score "
            "threshold (true object masks) with the backend's score, green: the one chosen."
            f'</p><div class="frames">{"".join(figures)}</div>')


def _motion_section(run_dir: Path) -> str:
    layout = _read_json(run_dir / "layout.json")
    joints = _read_json(run_dir / "joints.json")
    parts = []
    base_path = None
    if joints and joints.get("t"):
        by_name = {j["name"]: j for j in joints["joints"]}
        if {"base_x", "base_y", "base_yaw"} <= set(by_name):
            base_path = list(zip(by_name["base_x"]["q"], by_name["base_y"]["q"],
                                 by_name["base_yaw"]["q"]))
    if layout:
        parts.append(f'<div class="chart">{topdown_map(layout, base_path)}</div>')
    if joints and joints.get("t"):
        limited = [j for j in joints["joints"] if j["name"] not in ("base_x", "base_y")]
        parts.append(f'<div class="chart">{joint_plots(joints["t"], limited)}</div>')
        closest = []
        for joint in joints["joints"]:
            lo, hi = joint.get("lower"), joint.get("upper")
            if lo is None or hi is None or not joint["q"]:
                continue
            margin = min(min(q - lo, hi - q) for q in joint["q"])
            closest.append(f"<tr><td>{html.escape(joint['name'])}</td><td>{lo:.3f}</td>"
                           f"<td>{hi:.3f}</td><td>{min(joint['q']):.3f}</td>"
                           f"<td>{max(joint['q']):.3f}</td><td>{margin:.3f}</td></tr>")
        parts.append("<details><summary>joint ranges used</summary><table><tr><th>joint</th>"
                     "<th>lower</th><th>upper</th><th>min</th><th>max</th><th>closest to a limit"
                     f"</th></tr>{''.join(closest)}</table></details>")
    return "".join(parts) or "<p>No joint log or layout in this run directory.</p>"


def _replay_section(run_dir: Path) -> str:
    path = run_dir / "replay.html"
    if not path.is_file():
        return ("<p>No replay recorded (set <code>output: {replay: true}</code> in the scenario)."
                "</p>")
    page = path.read_text(encoding="utf-8")
    return ('<p>Drake Meshcat recording: use the controls (Animation: play, time) to replay; '
            'drag to orbit.</p><iframe class="replay" title="Meshcat replay" '
            f'srcdoc="{html.escape(page, quote=True)}"></iframe>')


def write_run_report(run_dir: Path) -> Path:
    """Write ``run_dir/report.html`` (and summary.json, trials.csv, subtasks.csv beside it)
    and return its path."""
    run_dir = Path(run_dir)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    labels = json.loads((run_dir / "labels.json").read_text()) if (run_dir / "labels.json").is_file() else {}
    scenario_text = (run_dir / "scenario.yaml").read_text() if (run_dir / "scenario.yaml").is_file() else ""
    frames = metrics.get("saved_frames", [])
    status = metrics.get("status", "?")
    events = _events(run_dir)
    write_summaries(run_dir, [], [row_from_run(run_dir)])

    summary = _rows([
        ("status", status + (f" — {metrics['error']}" if metrics.get("error") else "")),
        ("simulated time", f"{metrics.get('sim_time_s', 0):.2f} s"),
        ("wall time", f"{metrics.get('wall_time_s', 0):.2f} s (build {metrics.get('build_time_s', 0):.2f} s)"),
        ("real-time factor", f"{metrics.get('real_time_factor', 0):.2f}"),
        ("camera frames", str(metrics.get("frames", 0))),
        ("objects", str(metrics.get("objects", 0))),
    ])
    camera_rows = "".join(
        f"<tr><td>{html.escape(name)}</td><td>{c['frames']}</td><td>{c['color_ms_mean']:.1f}</td>"
        f"<td>{c['depth_ms_mean']:.1f}</td><td>{c['label_ms_mean']:.1f}</td></tr>"
        for name, c in metrics.get("cameras", {}).items()
    )
    figures = []
    for frame in sorted(frames, key=lambda f: (f["camera"] != "head", f["camera"], f["index"])):
        caption = f"{frame['camera']} frame {frame['index']} at t = {frame['time']:.2f} s"
        for kind in ("color", "depth", "label"):
            path = run_dir / frame[kind]
            if path.is_file():
                figures.append(f"<figure>{_img(path)}<figcaption>{html.escape(caption)}: "
                               f"{kind}</figcaption></figure>")
    objects = [v for v in labels.values() if v.get("kind") == "object"]
    object_rows = "".join(
        f"<tr><td>{html.escape(o['name'])}</td><td>{html.escape(o['category'])}</td>"
        f"<td>{o['variant']}</td></tr>" for o in objects
    )
    page = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>afx run report — {html.escape(run_dir.name)}</title>
<style>{_STYLE}</style></head><body>
<h1>Run report: {html.escape(run_dir.name)}</h1>
<p class="{'ok' if status == 'ok' else 'failed'}">{html.escape(status)}</p>
<table>{summary}</table>
<h2>Goal and sub-tasks</h2>
{_goal_section(metrics, run_dir)}
<h2>Decisions (affordance reasoning)</h2>
{_decisions_section(run_dir, events, labels)}
<h2>Map and motion</h2>
{_motion_section(run_dir)}
<h2>Replay</h2>
{_replay_section(run_dir)}
<h2>Cameras (mean render time per frame, ms)</h2>
<table><tr><th>camera</th><th>frames</th><th>colour</th><th>depth</th><th>label</th></tr>{camera_rows}</table>
<h2>Frames</h2>
<div class="frames">{''.join(figures) or '<p>No frames were saved.</p>'}</div>
<h2>Visible in the last frame</h2>
{_legend(labels, _visible_labels(run_dir, frames))}
<h2>Objects in the scene</h2>
<table><tr><th>name</th><th>category</th><th>variant</th></tr>{object_rows}</table>
<h2>Resolved scenario</h2>
<details><summary>scenario.yaml</summary><pre>{html.escape(scenario_text)}</pre></details>
</body></html>
"""
    path = run_dir / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
