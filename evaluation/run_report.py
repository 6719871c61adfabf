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
"""


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(path.name)}">'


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


def write_run_report(run_dir: Path) -> Path:
    """Write ``run_dir/report.html`` and return its path."""
    run_dir = Path(run_dir)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    labels = json.loads((run_dir / "labels.json").read_text()) if (run_dir / "labels.json").is_file() else {}
    scenario_text = (run_dir / "scenario.yaml").read_text() if (run_dir / "scenario.yaml").is_file() else ""
    frames = metrics.get("saved_frames", [])
    status = metrics.get("status", "?")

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
