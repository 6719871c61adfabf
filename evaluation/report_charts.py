"""The report's charts, drawn with matplotlib as inline SVG (crisp, no extra files).

Each function takes plain data read from run-directory files and returns an ``<svg>`` string.
"""

from __future__ import annotations

import io
import math
from itertools import count

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402
from matplotlib.transforms import Affine2D  # noqa: E402

from systems.outcomes import PHASES, STEPS  # noqa: E402

STEP_COLORS = {"reasoning": "#4a7ab5", "grasp": "#e69138", "place": "#6aa84f"}
_ids = count()


def _svg(fig, tight: bool = True) -> str:
    """The figure as an <svg> element; text stays text and ids stay unique in one page."""
    buffer = io.StringIO()
    with plt.rc_context({"svg.fonttype": "none", "svg.hashsalt": f"afx{next(_ids)}"}):
        fig.savefig(buffer, format="svg", bbox_inches="tight" if tight else None)
    plt.close(fig)
    text = buffer.getvalue()
    return text[text.index("<svg"):]


def step_bars(groups: dict[str, dict[str, float | None]], title: str) -> str:
    """Grouped bars: for each group (method), cumulative success per step, in percent."""
    names = list(groups)
    width = 0.8 / len(STEPS)
    fig, axis = plt.subplots(figsize=(max(4.5, 1.6 * len(names) + 2), 3.4))
    for k, step in enumerate(STEPS):
        values = [100 * (groups[n].get(step) or 0.0) for n in names]
        xs = [i + (k - (len(STEPS) - 1) / 2) * width for i in range(len(names))]
        bars = axis.bar(xs, values, width, label=step, color=STEP_COLORS[step])
        for bar, n in zip(bars, names):
            rate = groups[n].get(step)
            axis.annotate("n/a" if rate is None else f"{100 * rate:.0f}",
                          (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                          ha="center", va="bottom", fontsize=8)
    axis.set_xticks(range(len(names)), names)
    axis.set_ylim(0, 110)
    axis.set_ylabel("success (%), cumulative")
    axis.set_title(title)
    axis.legend(ncols=3, fontsize=8, loc="upper right")
    axis.grid(axis="y", alpha=0.3)
    return _svg(fig)


def phase_bars(per_group: dict[str, dict[str, float]], title: str) -> str:
    """Stacked horizontal bars: mean seconds per executor phase, one bar per group."""
    names = list(per_group)
    seen: list[str] = []
    for times in per_group.values():
        seen += [p for p in times if p not in seen]
    # The executor's phases first, in their order, so each keeps its colour in every report.
    phases = [p for p in PHASES if p in seen] + [p for p in seen if p not in PHASES]
    fig, axis = plt.subplots(figsize=(7.5, 0.55 * len(names) + 1.4))
    left = [0.0] * len(names)
    cmap = plt.get_cmap("tab10")
    for k, phase in enumerate(phases):
        values = [per_group[n].get(phase, 0.0) for n in names]
        slot = PHASES.index(phase) if phase in PHASES else len(PHASES) + k
        axis.barh(names, values, left=left, color=cmap(slot % 10), label=phase)
        left = [a + b for a, b in zip(left, values)]
    axis.set_xlabel("mean wall time per sub-task (s)")
    axis.set_title(title)
    axis.legend(fontsize=7, ncols=3, loc="lower right")
    axis.invert_yaxis()
    return _svg(fig)


def topdown_map(layout: dict, base_path: list[tuple[float, float, float]] | None) -> str:
    """The room from above: walls, furniture footprints, objects, and the base's path."""
    fig, axis = plt.subplots(figsize=(6.2, 5.2))
    sx, sy = layout.get("room_size", [6.0, 5.0])
    axis.add_patch(Rectangle((-sx / 2, -sy / 2), sx, sy, fill=False, lw=2, color="#555"))
    for piece in layout.get("furniture", []):
        length, depth = piece["size"][0], piece["size"][1]
        x, y = piece["xy"]
        patch = Rectangle((-length / 2, -depth / 2), length, depth, color="#c9b28f", alpha=0.8)
        patch.set_transform(Affine2D().rotate(piece["yaw"]).translate(x, y) + axis.transData)
        axis.add_patch(patch)
        axis.annotate(piece["name"], (x, y), ha="center", va="center", fontsize=7)
    for obj in layout.get("objects", []):
        x, y = obj["xyz"][0], obj["xyz"][1]
        axis.add_patch(Circle((x, y), max(0.02, obj.get("radius", 0.04)), color="#3d85c6"))
        axis.annotate(obj["name"], (x, y), xytext=(3, 3), textcoords="offset points", fontsize=6)
    if base_path:
        xs = [p[0] for p in base_path]
        ys = [p[1] for p in base_path]
        axis.plot(xs, ys, "-", color="#cc0000", lw=1.5, label="base path")
        axis.plot(xs[:1], ys[:1], "o", color="#cc0000", label="start")
        end_yaw = base_path[-1][2]
        axis.annotate("", (xs[-1] + 0.25 * math.cos(end_yaw), ys[-1] + 0.25 * math.sin(end_yaw)),
                      (xs[-1], ys[-1]), arrowprops={"arrowstyle": "->", "color": "#cc0000"})
        axis.legend(fontsize=7, loc="upper right")
    axis.set_xlim(-sx / 2 - 0.2, sx / 2 + 0.2)
    axis.set_ylim(-sy / 2 - 0.2, sy / 2 + 0.2)
    axis.set_aspect("equal")
    axis.set_xlabel("x (m)")
    axis.set_ylabel("y (m)")
    axis.set_title("top-down map")
    return _svg(fig)


def joint_plots(times: list[float], joints: list[dict]) -> str:
    """Each joint's position scaled to its range (0 = lower, 1 = upper limit) over time: arm
    joints in one panel, the others in a second, so closeness to a limit reads at a glance."""
    groups = [[j for j in joints if j["name"].startswith("arm_")],
              [j for j in joints if not j["name"].startswith("arm_")]]
    groups = [g for g in groups if g]
    fig, axes = plt.subplots(1, len(groups), figsize=(12, 3.2), squeeze=False,
                             layout="constrained")
    for axis, group in zip(axes[0], groups):
        for joint in group:
            lo, hi = joint.get("lower"), joint.get("upper")
            if lo is None or hi is None or hi <= lo:
                continue
            axis.plot(times, [(q - lo) / (hi - lo) for q in joint["q"]], lw=1.2,
                      label=joint["name"])
        for limit in (0.0, 1.0):
            axis.axhline(limit, color="#cc0000", ls="--", lw=0.8)
        axis.set_ylim(-0.05, 1.05)
        axis.set_xlabel("time (s)")
        axis.set_ylabel("position in range (0 lower, 1 upper)")
        axis.legend(fontsize=6, ncols=2, loc="best")
    fig.suptitle("joint positions against their limits (dashed)", fontsize=9)
    return _svg(fig, tight=False)
