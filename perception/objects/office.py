"""Generators for desk tools: pencil cup, scissors, tape, stapler, ruler.

Flat tools (scissors, rulers) lie on the table; staplers and tape rolls sit on their base.
Printed detail (tick marks, the anvil, a pivot screw) are thin inlays without collision.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from perception.objects import shapes
from perception.objects.appearance import pick_color, pick_color_or
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def _pencil(length: float, radius: float, ctx: BuildContext) -> list[ObjectPart]:
    """A hexagonal pencil standing on its tip along +z, eraser up (for the pencil cup)."""
    tip_l = 0.018
    barrel = shapes.revolved([(0.0, tip_l), (radius, tip_l), (radius, length - 0.01), (0.0, length - 0.01)], 6)
    tip = shapes.revolved([(0.0, 0.0), (0.25 * radius, 0.0), (0.9 * radius, tip_l + 0.001), (0.0, tip_l + 0.001)], 12)
    eraser = shapes.revolved([(0.0, length - 0.011), (0.85 * radius, length - 0.011), (0.85 * radius, length),
                              (0.0, length)], 12)
    return [ObjectPart("barrel", barrel, pick_color(ctx.rng, "pencil")),
            ObjectPart("tip", tip, pick_color(ctx.rng, "wood")),
            ObjectPart("eraser", eraser, pick_color(ctx.rng, "eraser"))]


def build_pencil_cup(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    r, h = ctx.size(p["radius"]), ctx.size(p["height"])
    sections = int(p.get("sections", 32))
    wall, bottom = p["wall"], p["bottom"]
    body = shapes.cup_shell(r, r * p.get("flare", 1.0), h, wall, bottom, sections=sections, chamfer=0.002)
    if sections < 12:  # polygonal cups: a flat side (not a corner) towards +x
        body = shapes.rotated(body, np.pi / sections, (0.0, 0.0, 1.0))
    color = pick_color(ctx.rng, p["palette"])
    parts = [ObjectPart("body", body, color)]
    if p.get("bands"):
        rim = pick_color(ctx.rng, p["bands"])
        bands = shapes.combine([shapes.ring(r - 0.0005, r + 0.0015, 0.0, 0.008, 32),
                                shapes.ring(r * p.get("flare", 1.0) - wall, r * p.get("flare", 1.0) + 0.0015,
                                            h - 0.008, h, 32)])
        parts.append(ObjectPart("bands", bands, rim))
    for i in range(p.get("pencils", 0)):
        ang = 2.0 * np.pi * i / p["pencils"] + 0.4
        tilt = np.deg2rad(7.0)
        at = np.array([0.45 * r * np.cos(ang), 0.45 * r * np.sin(ang), bottom + 0.001])
        for q in _pencil(ctx.size(0.17), 0.0038, ctx):
            m = shapes.rotated(q.mesh, tilt, (-np.sin(ang), np.cos(ang), 0.0))
            parts.append(ObjectPart(f"pencil{i}_{q.name}", shapes.translated(m, at), q.rgba))
    return parts


PENCIL_CUP = CategoryDef(
    name="pencil_cup",
    description="Desk pencil cup: open round, square or hexagonal shell; the held-out one holds pencils.",
    variants=(
        dict(name="round_ceramic", radius=0.037, height=0.100, wall=0.004, bottom=0.006, palette="ceramic", mass=0.25),
        dict(name="mesh_metal", radius=0.040, height=0.098, wall=0.0015, bottom=0.002, bands="dark_metal",
             palette="dark_metal", mass=0.15, friction=0.5),
        dict(name="square_plastic", radius=0.052, height=0.100, sections=4, wall=0.003, bottom=0.003,
             palette="plastic", mass=0.08, friction=0.5),
        dict(name="hex_wood", radius=0.042, height=0.095, sections=6, wall=0.006, bottom=0.008, palette="wood",
             mass=0.18),
        dict(name="tapered_bamboo", radius=0.032, height=0.105, flare=1.3, wall=0.004, bottom=0.006, palette="wood",
             mass=0.12),
        dict(name="with_pencils", radius=0.037, height=0.100, wall=0.004, bottom=0.006, pencils=3, palette="ceramic",
             mass=0.30),
    ),
    build=build_pencil_cup,
    extent_min=(0.065, 0.065, 0.090),
    extent_max=(0.090, 0.090, 0.190),
    mass_range=(0.05, 0.40),
    friction=0.6,
)


def build_scissors(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Pivot at the origin, blades towards -x (slightly open), finger loops towards +x."""
    blade_l, blade_w, bt = ctx.size(p["blade"][0]), p["blade"][1], p["blade"][2]
    (a1, b1), (a2, b2) = p["loops"]
    rw, rz = p["loop_tube"]
    half = np.deg2rad(p.get("open_deg", 5.0)) / 2.0
    blade_color = pick_color(ctx.rng, p.get("blade_palette", "metal"))
    handle_color = pick_color_or(ctx.rng, p.get("handle_palette"), blade_color)
    tip_w = 0.15 if p["tip"] == "point" else 0.6
    xs, w = shapes.keyframe_stations([(-blade_l, tip_w * blade_w), (-0.6 * blade_l, 0.8 * blade_w),
                                      (-0.1 * blade_l, blade_w), (0.012, 0.8 * blade_w)], 8)
    blades, loops, shanks = [], [], []
    shank = 0.012
    for k, (sgn, (a, b)) in enumerate(((1.0, (a1, b1)), (-1.0, (a2, b2)))):
        line = -sgn * np.tan(half)  # each half of the scissors is straight through the pivot
        blades.append(shapes.flat_strip(xs, line * xs, w, bt * (k + 0.5), bt, 0.3, 2))
        cx = shank + a + rw
        cy = -sgn * (b + rw + 0.003)
        loops.append(shapes.translated(shapes.loop_ring(a, b, rw, rz, 24, 8), (cx, cy, rz)))
        sx = np.array([0.0, shank + rw])  # from the pivot to the loop's inner edge
        shanks.append(shapes.flat_strip(sx, sx / (shank + rw) * cy, 0.007, 0.8 * rz, 1.6 * rz, 0.3, 2))
    parts = [ObjectPart("blades", shapes.combine(blades), blade_color),
             ObjectPart("loops", shapes.combine(loops + shanks), handle_color),
             ObjectPart("pivot", shapes.cylinder(0.003, bt, 2 * bt + 0.0008, sections=12), pick_color(ctx.rng, "metal"),
                        collision=False)]
    return parts


SCISSORS = CategoryDef(
    name="scissors",
    description="Scissors lying flat: two stacked blades slightly open at a pivot, two flat finger loops.",
    variants=(
        dict(name="office_21cm", blade=(0.110, 0.014, 0.0018), tip="point", loops=((0.026, 0.016), (0.026, 0.016)),
             loop_tube=(0.0045, 0.0042), handle_palette="plastic", mass=0.080),
        dict(name="kitchen_shears", blade=(0.115, 0.020, 0.0025), tip="point", loops=((0.030, 0.018), (0.034, 0.020)),
             loop_tube=(0.0055, 0.0050), handle_palette="rubber", mass=0.150),
        dict(name="kids_round_tip", blade=(0.055, 0.012, 0.0015), tip="round", loops=((0.020, 0.014), (0.020, 0.014)),
             loop_tube=(0.0045, 0.0040), handle_palette="plastic", mass=0.030),
        dict(name="tailor", blade=(0.140, 0.020, 0.0030), tip="point", loops=((0.028, 0.015), (0.042, 0.020)),
             loop_tube=(0.0050, 0.0045), handle_palette="dark_metal", mass=0.220),
        dict(name="embroidery", blade=(0.040, 0.008, 0.0015), tip="point", loops=((0.013, 0.010), (0.013, 0.010)),
             loop_tube=(0.0025, 0.0025), blade_palette="gold", mass=0.025),
        dict(name="asymmetric_craft", blade=(0.095, 0.013, 0.0018), tip="point",
             loops=((0.020, 0.013), (0.036, 0.019)), loop_tube=(0.0045, 0.0040), handle_palette="plastic",
             mass=0.090),
    ),
    build=build_scissors,
    extent_min=(0.078, 0.040, 0.004),
    extent_max=(0.260, 0.110, 0.013),
    mass_range=(0.015, 0.260),
    friction=0.5,
)


def build_tape(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    r_in, r_out, width = p["roll"]
    r_out, width = ctx.size(r_out), ctx.size(width)
    core_t = 0.0015
    core = shapes.ring(r_in, r_in + core_t, 0.0, width, 32)
    tape = shapes.ring(r_in + core_t - 0.0002, r_out, 0.0003, width - 0.0003, 32)
    tape_color = pick_color(ctx.rng, p["palette"], alpha=p.get("alpha", 1.0))
    parts = [ObjectPart("core", core, pick_color(ctx.rng, "cardboard")), ObjectPart("tape", tape, tape_color)]
    if p.get("dispenser"):
        # stand the roll in a weighted dispenser: roll axis along y, cutting blade at +x
        length, height = p["dispenser"]
        axis = (-0.2 * length, 0.0, 0.55 * height)
        parts = [ObjectPart(q.name, shapes.translated(shapes.rotated(q.mesh, np.pi / 2.0, (1.0, 0.0, 0.0)),
                                                      (axis[0], axis[1] + width / 2.0, axis[2])), q.rgba)
                 for q in parts]
        hl = length / 2.0
        side = np.array([(-hl, 0.0), (hl, 0.0), (hl, 0.35 * height), (0.3 * hl, 0.75 * height),
                         (-0.2 * hl, 0.80 * height), (-0.8 * hl, 0.6 * height), (-hl, 0.3 * height)])
        body = shapes.extruded(side, -width / 2.0 - 0.006, width / 2.0 + 0.006, "y")
        parts.append(ObjectPart("dispenser", body, pick_color(ctx.rng, p["body_palette"])))
        blade = shapes.box_between((hl - 0.012, -width / 2.0 - 0.002, 0.35 * height - 0.004),
                                   (hl + 0.001, width / 2.0 + 0.002, 0.35 * height + 0.003))
        parts.append(ObjectPart("blade", blade, pick_color(ctx.rng, "metal")))
    return parts


TAPE = CategoryDef(
    name="tape",
    description="Roll of tape lying flat (card core, tape layers); the held-out one sits in a desk dispenser.",
    variants=(
        dict(name="clear_office", roll=(0.0125, 0.024, 0.019), palette="clear_plastic", alpha=0.6, mass=0.020),
        dict(name="masking", roll=(0.038, 0.052, 0.024), palette="tape", mass=0.080),
        dict(name="duct", roll=(0.038, 0.058, 0.048), palette="metal", mass=0.200),
        dict(name="packing_brown", roll=(0.038, 0.055, 0.048), palette="tape", alpha=0.9, mass=0.150),
        dict(name="washi", roll=(0.0125, 0.019, 0.015), palette="print", mass=0.010),
        dict(name="desk_dispenser", roll=(0.0125, 0.024, 0.019), dispenser=(0.150, 0.075), palette="clear_plastic",
             alpha=0.6, body_palette="plastic", mass=0.450),
    ),
    build=build_tape,
    extent_min=(0.034, 0.028, 0.013),
    extent_max=(0.160, 0.125, 0.072),
    mass_range=(0.005, 0.600),
    friction=0.6,
)


def build_stapler(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    length, width, height = (ctx.size(v) for v in p["size"])
    hl = length / 2.0
    base_t = p.get("base_t", 0.012)
    base_color = pick_color(ctx.rng, p.get("base_palette", "dark_metal"))
    color = pick_color(ctx.rng, p["palette"])
    outline = lambda a, b: shapes.rounded_rectangle(a, b, 0.008, per_corner=4)  # noqa: E731
    base = shapes.beveled_slab(outline, length, width, base_t, 0.003)
    parts = [ObjectPart("base", base, base_color)]
    if p.get("electric"):
        body = shapes.beveled_slab(outline, 0.75 * length, 0.95 * width, height - base_t + 0.001, 0.008)
        parts.append(ObjectPart("body", shapes.translated(body, (0.125 * length, 0.0, base_t - 0.001)), color))
        slot = shapes.box_between((-0.25 * length - 0.0005, -0.3 * width, base_t + 0.004),
                                  (-0.25 * length + 0.004, 0.3 * width, base_t + 0.012))
        parts.append(ObjectPart("slot", slot, pick_color(ctx.rng, "screen"), collision=False))
        return parts
    z_arm = base_t + 0.004
    mag = shapes.box_between((-hl + 0.012, -0.3 * width, base_t - 0.001), (hl - 0.008, 0.3 * width, z_arm + 0.008))
    parts.append(ObjectPart("magazine", mag, pick_color(ctx.rng, "metal")))
    # the arm: hull of its bottom outline, rising from the hinge (+x) to leave a gap over the
    # anvil at the nose, and a top outline sloping down from the hinge to the nose
    ring = outline(length - 0.004, 0.9 * width)
    back = (ring[:, 0] + hl) / length  # 0 at the nose, 1 at the hinge
    top = z_arm + (height - z_arm) * (0.7 + 0.3 * back)
    bottom = z_arm + 0.35 * (height - z_arm) * (1.0 - back) ** 2
    arm_pts = np.vstack([np.column_stack([ring * [1.0, 0.85], bottom]), np.column_stack([ring, top])])
    parts.append(ObjectPart("arm", shapes.hull(arm_pts), color))
    anvil = shapes.box_between((-hl + 0.006, -0.2 * width, base_t - 0.0005), (-hl + 0.03, 0.2 * width,
                                                                               base_t + 0.0004))
    parts.append(ObjectPart("anvil", anvil, pick_color(ctx.rng, "metal"), collision=False))
    return parts


STAPLER = CategoryDef(
    name="stapler",
    description="Desk stapler on its base: base plate, staple magazine and a sloping top arm.",
    variants=(
        dict(name="standard_desk", size=(0.160, 0.040, 0.055), palette="plastic", mass=0.25),
        dict(name="mini", size=(0.100, 0.028, 0.038), base_t=0.009, palette="plastic", mass=0.06),
        dict(name="heavy_duty", size=(0.280, 0.065, 0.105), base_t=0.018, palette="dark_metal",
             base_palette="rubber", mass=1.10),
        dict(name="full_strip_metal", size=(0.200, 0.045, 0.062), palette="metal", mass=0.40),
        dict(name="half_strip_plastic", size=(0.130, 0.035, 0.050), palette="plastic", base_palette="plastic",
             mass=0.12),
        dict(name="electric", size=(0.140, 0.070, 0.070), base_t=0.010, electric=True, palette="electronics",
             mass=0.50),
    ),
    build=build_stapler,
    extent_min=(0.092, 0.025, 0.034),
    extent_max=(0.295, 0.075, 0.115),
    mass_range=(0.04, 1.30),
    friction=0.6,
)


def _ticks(length: float, y_edge: float, z: float, every: float = 0.01) -> Any:
    """Tick marks along x at the +y edge ``y_edge`` (longer every fifth)."""
    n = int(length / every)
    xs = -n * every / 2.0 + np.arange(n + 1) * every
    tick = np.where(np.arange(n + 1) % 5 == 0, 0.008, 0.004)
    lo = np.column_stack([xs - 0.0003, y_edge - tick, np.full(n + 1, z - 0.0001)])
    hi = np.column_stack([xs + 0.0003, np.full(n + 1, y_edge), np.full(n + 1, z + 0.0002)])
    return shapes.boxes(lo, hi)


def build_ruler(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    length, width, t = ctx.size(p["size"][0]), p["size"][1], p["size"][2]
    color = pick_color(ctx.rng, p["palette"], alpha=p.get("alpha", 1.0))
    kind = p.get("kind", "flat")
    ink = pick_color(ctx.rng, "ink")
    if kind == "triangular":
        tri = np.array([(-width / 2.0, 0.0), (width / 2.0, 0.0), (0.0, width * np.sqrt(3.0) / 2.0)])
        return [ObjectPart("body", shapes.extruded(tri, -length / 2.0, length / 2.0, "x"), color)]
    if kind == "set_square":
        tri = np.array([(-length / 2.0, -length / 2.0), (length / 2.0, -length / 2.0), (-length / 2.0, length / 2.0)])
        body = shapes.prism(tri, 0.0, t)
        ticks = shapes.translated(_ticks(0.9 * length, 0.0, t), (0.0, -length / 2.0 + 0.0085, 0.0))
        return [ObjectPart("body", body, color), ObjectPart("ticks", ticks, ink, collision=False)]
    outline = lambda w, d: shapes.rounded_rectangle(w, d, 0.002, per_corner=3)  # noqa: E731
    body = shapes.beveled_slab(outline, length, width, t, 0.3 * t)
    ticks = _ticks(length - 0.012, width / 2.0 - 0.0008, t)
    return [ObjectPart("body", body, color), ObjectPart("ticks", ticks, ink, collision=False)]


RULER = CategoryDef(
    name="ruler",
    description="Ruler lying flat with printed centimetre ticks: straight rulers, a triangular scale, a set square.",
    variants=(
        dict(name="plastic_30cm", size=(0.315, 0.032, 0.003), palette="clear_plastic", alpha=0.7, mass=0.020),
        dict(name="wooden_30cm", size=(0.305, 0.030, 0.004), palette="wood", mass=0.025),
        dict(name="steel_30cm", size=(0.320, 0.025, 0.0012), palette="metal", mass=0.070),
        dict(name="short_15cm", size=(0.160, 0.030, 0.002), palette="plastic", mass=0.008),
        dict(name="triangular_scale", size=(0.300, 0.030, 0.026), kind="triangular", palette="white", mass=0.050),
        dict(name="set_square", size=(0.200, 0.200, 0.003), kind="set_square", palette="clear_plastic", alpha=0.7,
             mass=0.030),
    ),
    build=build_ruler,
    extent_min=(0.150, 0.024, 0.0011),
    extent_max=(0.335, 0.210, 0.028),
    mass_range=(0.004, 0.090),
    friction=0.5,
)

CATEGORY_DEFS = (PENCIL_CUP, SCISSORS, TAPE, STAPLER, RULER)
