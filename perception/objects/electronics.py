"""Generators for small electronics lying on a desk: keyboard, mouse, phone, remote.

Cases are bevelled slabs (:func:`shapes.beveled_slab`), wedges or convex shells; keys and
buttons are boxes built in one mesh (:func:`shapes.boxes`). Key caps stand proud of the case,
so they collide; printed or flush detail (screens, labels) are inlays without collision.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def _key_grid(x0: float, y0: float, cols: int, rows: int, pitch: float, cap: float, z_of: Any,
              key_h: float, wide_row: int | None = None) -> trimesh.Trimesh:
    """Rows of key caps from corner (x0, y0) along +x and +y; ``z_of(y)`` is the deck height.
    Row ``wide_row`` gets a space bar in the middle instead of its central keys."""
    lo, hi = [], []
    mid = cols // 2
    for r in range(rows):
        y = y0 + r * pitch
        z = float(z_of(y + cap / 2.0))
        spans = [(c, c) for c in range(cols)]
        if r == wide_row:
            spans = [(c, c) for c in range(cols) if abs(c - mid) > 3] + [(mid - 3, mid + 3)]
        for c0, c1 in spans:
            lo.append((x0 + c0 * pitch, y, z - 0.001))
            hi.append((x0 + c1 * pitch + cap, y + cap, z + key_h))
    return shapes.boxes(np.asarray(lo), np.asarray(hi))


def build_keyboard(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    length, depth = ctx.size(p["size"][0]), ctx.size(p["size"][1])
    h_front, h_back = p["heights"]
    hl, hd = length / 2.0, depth / 2.0
    outline = shapes.rounded_rectangle(length, depth, 0.008, per_corner=3)
    top = h_front + (h_back - h_front) * (outline[:, 1] + hd) / depth
    case = shapes.hull(np.vstack([np.column_stack([outline, np.zeros(len(outline))]),
                                  np.column_stack([outline, top])]))
    case_color = pick_color(ctx.rng, p["palette"])
    parts = [ObjectPart("case", case, case_color)]

    def deck(y: float) -> float:
        return h_front + (h_back - h_front) * (y + hd) / depth

    pitch, cap = p["pitch"], p["pitch"] - 0.003
    cols, rows = p["keys"]
    margin = p.get("margin", 0.012)
    y0 = -hd + margin + (p.get("rest", 0.0))
    keys = [_key_grid(-hl + margin, y0, cols, rows, pitch, cap, deck, p["key_h"], wide_row=0)]
    if p.get("numpad"):
        x_np = -hl + margin + cols * pitch + 0.012
        keys.append(_key_grid(x_np, y0, 4, rows - 1, pitch, cap, deck, p["key_h"]))
    parts.append(ObjectPart("keys", shapes.combine(keys), pick_color(ctx.rng, p.get("key_palette", "keys"))))
    if p.get("rest"):  # a palm rest along the front edge
        rest = shapes.beveled_slab(lambda w, d: shapes.rounded_rectangle(w, d, 0.01, per_corner=3),
                                   length - 0.01, p["rest"] - 0.004, 0.9 * h_front, 0.004)
        parts.append(ObjectPart("palm_rest", shapes.translated(rest, (0.0, -hd + p["rest"] / 2.0, 0.0)),
                                pick_color(ctx.rng, "rubber")))
    return parts


KEYBOARD = CategoryDef(
    name="keyboard",
    description="Computer keyboard lying on a desk: wedge case with rows of key caps (space bar, numpad).",
    variants=(
        dict(name="full_size", size=(0.440, 0.135), heights=(0.018, 0.030), keys=(15, 6), pitch=0.019, key_h=0.007,
             numpad=True, palette="electronics", mass=0.75),
        dict(name="tenkeyless", size=(0.360, 0.135), heights=(0.020, 0.032), keys=(17, 6), pitch=0.019, key_h=0.008,
             palette="electronics", mass=0.70),
        dict(name="compact_60", size=(0.295, 0.105), heights=(0.020, 0.030), keys=(14, 5), pitch=0.019, key_h=0.008,
             palette="electronics", mass=0.55),
        dict(name="slim_wireless", size=(0.430, 0.120), heights=(0.006, 0.011), keys=(15, 6), pitch=0.018,
             key_h=0.002, numpad=True, margin=0.010, palette="laptop_shell", key_palette="white", mass=0.45),
        dict(name="mini_bluetooth", size=(0.250, 0.120), heights=(0.006, 0.010), keys=(13, 5), pitch=0.018,
             key_h=0.002, palette="laptop_shell", mass=0.20),
        dict(name="with_palm_rest", size=(0.445, 0.200), heights=(0.020, 0.034), keys=(15, 6), pitch=0.019,
             key_h=0.007, numpad=True, rest=0.065, palette="electronics", mass=1.00),
    ),
    build=build_keyboard,
    extent_min=(0.235, 0.100, 0.008),
    extent_max=(0.470, 0.215, 0.045),
    mass_range=(0.15, 1.20),
    friction=0.7,
)


def build_mouse(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    length, width, height = (ctx.size(v) for v in p["size"])

    def hand_shape(v: np.ndarray) -> np.ndarray:
        """Taper towards the front (-x) with the hump behind the middle; a vertical mouse leans."""
        v = v.copy()
        f = v[:, 0] / length + 0.5  # 0 at the front, 1 at the back
        v[:, 1] *= 0.82 + 0.18 * f
        v[:, 2] *= 0.75 + 0.25 * np.sin(np.pi * np.clip(0.15 + 0.75 * f, 0.0, 1.0))
        v[:, 1] -= p.get("tilt", 0.0) * v[:, 2]
        return v

    # the upper half of a superellipsoid, on its flat base
    shell = shapes.superellipsoid((length, width, height), p.get("e_vertical", 0.7), p.get("e_horizontal", 0.9),
                                  n_lat=12, n_lon=24, flat_bottom=1.0, warp=hand_shape)
    parts = [ObjectPart("shell", shell, pick_color(ctx.rng, p["palette"]))]
    dark = pick_color(ctx.rng, "screen")
    y_ridge = -p.get("tilt", 0.0) * height  # where the top is, for a leaning shell
    if p.get("wheel", True):
        xs = np.linspace(-0.46 * length, -0.06 * length, 8)
        z_top = shapes.top_height(shell, xs, np.full(len(xs), y_ridge))
        split = shapes.flat_strip(xs, y_ridge, 0.0012, z_top - 0.001, 0.0026, 0.3, 2)
        parts.append(ObjectPart("button_split", split, dark, collision=False))
        x_w = -0.22 * length
        z_w = float(shapes.top_height(shell, x_w, y_ridge)[0])
        wheel = shapes.rotated(shapes.cylinder(0.009, -0.0035, 0.0035, sections=16), np.pi / 2.0, (1.0, 0.0, 0.0))
        parts.append(ObjectPart("wheel", shapes.translated(wheel, (x_w, y_ridge, z_w - 0.0065)), dark,
                                collision=False))
    if p.get("ball"):
        r = p["ball"]
        x_b, y_b = 0.05 * length, -0.18 * width
        z_b = float(shapes.top_height(shell, x_b, y_b)[0])
        ball = shapes.translated(trimesh.creation.icosphere(2, r), (x_b, y_b, z_b - 0.4 * r))
        parts.append(ObjectPart("ball", shapes.solid(ball), pick_color(ctx.rng, "plastic")))
    return parts


MOUSE = CategoryDef(
    name="mouse",
    description="Computer mouse: a convex hand-shaped shell on a flat base, button split and scroll wheel.",
    variants=(
        dict(name="office", size=(0.115, 0.062, 0.038), palette="electronics", mass=0.090),
        dict(name="gaming", size=(0.128, 0.068, 0.042), e_horizontal=0.8, palette="electronics", mass=0.110),
        dict(name="travel_mini", size=(0.095, 0.055, 0.032), palette="plastic", mass=0.060),
        dict(name="flat_touch", size=(0.113, 0.057, 0.022), e_vertical=0.5, wheel=False, palette="white", mass=0.100),
        dict(name="vertical", size=(0.120, 0.065, 0.072), e_horizontal=0.8, tilt=0.35, palette="electronics",
             mass=0.130),
        dict(name="trackball", size=(0.130, 0.090, 0.045), wheel=False, ball=0.017, palette="electronics",
             mass=0.200),
    ),
    build=build_mouse,
    extent_min=(0.088, 0.046, 0.020),
    extent_max=(0.140, 0.100, 0.080),
    mass_range=(0.04, 0.25),
    friction=0.6,
)


def _rounded(radius: float) -> Any:
    return lambda w, d: shapes.rounded_rectangle(w, d, radius, per_corner=5)


def _inlay(outline: Any, w: float, d: float, z: float, at: tuple[float, float] = (0.0, 0.0)) -> trimesh.Trimesh:
    """A flush panel (screen, label) on a top face at height ``z``."""
    return shapes.translated(shapes.prism(outline(w, d), z - 0.0003, z + 0.0002), (at[0], at[1], 0.0))


def _button_grid(x0: float, x1: float, cols: int, rows: int, width: float, z: float, size: float) -> trimesh.Trimesh:
    """``rows`` x ``cols`` buttons spread over x in [x0, x1] and ``width`` across, on a face at ``z``."""
    xs = np.linspace(x0, x1, rows)
    ys = np.linspace(-width / 2.0, width / 2.0, cols) if cols > 1 else np.zeros(1)
    cx, cy = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    lo = np.column_stack([cx - size / 2.0, cy - size / 2.0, np.full(len(cx), z - 0.0005)])
    return shapes.boxes(lo, lo + np.array([size, size, 0.0005 + 0.0015]))


def build_phone(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Lying screen up, long side along x."""
    length, width, t = ctx.size(p["size"][0]), ctx.size(p["size"][1]), p["size"][2]
    corner = p.get("corner", 0.009)
    outline = _rounded(corner)
    body = shapes.beveled_slab(outline, length, width, t, p.get("bevel", 0.0015))
    parts = [ObjectPart("body", body, pick_color(ctx.rng, p.get("palette", "electronics")))]
    screen = pick_color(ctx.rng, "screen")
    if p.get("keypad"):
        parts.append(ObjectPart("screen", _inlay(_rounded(0.002), 0.38 * length, 0.75 * width, t,
                                                 (-0.22 * length, 0.0)), screen, collision=False))
        parts.append(ObjectPart("keypad", _button_grid(0.08 * length, 0.40 * length, 3, 4, 0.55 * width, t, 0.009),
                                pick_color(ctx.rng, "keys")))
    else:
        sl, sw = p.get("screen", (0.96, 0.93))
        parts.append(ObjectPart("screen", _inlay(_rounded(max(corner - 0.002, 0.001)), sl * length - 0.002,
                                                 sw * width - 0.002, t, p.get("screen_at", (0.0, 0.0))),
                                screen, collision=False))
    if p.get("hinge"):  # a folded flip phone: the hinge across the middle
        hinge = shapes.rotated(shapes.cylinder(0.5 * t, -0.45 * width, 0.45 * width, sections=16), np.pi / 2.0,
                               (1.0, 0.0, 0.0))
        parts.append(ObjectPart("hinge", shapes.translated(hinge, (0.5 * length - 0.004, 0.0, 0.5 * t)),
                                pick_color(ctx.rng, "metal"), collision=False))
    return parts


PHONE = CategoryDef(
    name="phone",
    description="Mobile phone lying screen up: bevelled slab with a screen inlay (folded flip, keypad phone).",
    variants=(
        dict(name="standard_6_1", size=(0.147, 0.0715, 0.0078), mass=0.17),
        dict(name="large_6_7", size=(0.161, 0.078, 0.0080), mass=0.21),
        dict(name="compact_5_4", size=(0.131, 0.064, 0.0074), mass=0.14),
        dict(name="rugged_case", size=(0.160, 0.080, 0.0150), corner=0.012, bevel=0.004, screen=(0.88, 0.82),
             palette="rubber", mass=0.28),
        dict(name="flip_folded", size=(0.086, 0.072, 0.0160), corner=0.008, bevel=0.003, screen=(0.40, 0.60),
             screen_at=(-0.015, 0.0), hinge=True, palette="laptop_shell", mass=0.19),
        dict(name="keypad_candybar", size=(0.115, 0.048, 0.0140), corner=0.008, bevel=0.003, keypad=True,
             palette="electronics", mass=0.09),
    ),
    build=build_phone,
    extent_min=(0.080, 0.045, 0.007),
    extent_max=(0.170, 0.085, 0.018),
    mass_range=(0.06, 0.32),
    friction=0.5,
)


def build_remote(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    length, width, t = ctx.size(p["size"][0]), ctx.size(p["size"][1]), p["size"][2]
    outline = _rounded(p.get("corner", 0.012))
    body = shapes.beveled_slab(outline, length, width, t, p.get("bevel", 0.004))
    parts = [ObjectPart("body", body, pick_color(ctx.rng, p.get("palette", "electronics")))]
    rows, cols = p["buttons"]
    parts.append(ObjectPart("buttons", _button_grid(-0.05 * length, 0.38 * length, cols, rows, 0.55 * width, t,
                                                    p.get("button", 0.008)), pick_color(ctx.rng, "keys")))
    if p.get("dpad", True):
        dpad = shapes.cylinder(0.22 * width, t - 0.0005, t + 0.0015, (-0.22 * length, 0.0), sections=20)
        parts.append(ObjectPart("dpad", dpad, pick_color(ctx.rng, "keys")))
    power = shapes.cylinder(0.004, t - 0.0005, t + 0.0012, (-0.42 * length, 0.3 * width), sections=12)
    parts.append(ObjectPart("power", power, (0.80, 0.12, 0.10, 1.0), collision=False))
    if p.get("lcd"):
        parts.append(ObjectPart("lcd", _inlay(_rounded(0.003), 0.28 * length, 0.75 * width, t, (-0.30 * length, 0.0)),
                                pick_color(ctx.rng, "screen"), collision=False))
    return parts


REMOTE = CategoryDef(
    name="remote",
    description="Remote control lying flat: rounded slab with a button grid, direction pad and power button.",
    variants=(
        dict(name="tv_standard", size=(0.190, 0.048, 0.022), buttons=(7, 3), mass=0.12),
        dict(name="streaming_slim", size=(0.135, 0.038, 0.016), buttons=(2, 2), corner=0.016, bevel=0.005,
             palette="laptop_shell", mass=0.05),
        dict(name="universal_long", size=(0.230, 0.055, 0.025), buttons=(9, 4), mass=0.16),
        dict(name="air_conditioner", size=(0.150, 0.052, 0.020), buttons=(4, 3), dpad=False, lcd=True,
             palette="white", mass=0.10),
        dict(name="set_top_box", size=(0.205, 0.050, 0.024), buttons=(6, 3), palette="laptop_shell", mass=0.13),
        dict(name="credit_card_slim", size=(0.086, 0.040, 0.007), buttons=(4, 3), button=0.006, corner=0.006,
             bevel=0.0015, dpad=False, palette="white", mass=0.02),
    ),
    build=build_remote,
    extent_min=(0.080, 0.035, 0.007),
    extent_max=(0.240, 0.060, 0.030),
    mass_range=(0.01, 0.22),
    friction=0.6,
)

CATEGORY_DEFS = (KEYBOARD, MOUSE, PHONE, REMOTE)
