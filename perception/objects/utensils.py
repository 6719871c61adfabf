"""Generators for cutlery and kitchen hand tools lying flat: spoon, fork, knife, spatula.

Each is built along x, head at -x and handle end at +x, from :func:`shapes.flat_strip`
cross-sections. Spoons, forks and spatulas are arched like real ones: the head lies on the
table, the neck rises and the handle comes back down to touch the table at its end, so the
piece rests on both ends with its centre of mass between them, and the raised neck leaves
room under it for the gripper's fingers. Knives lie flat, blade and handle on the table.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color, pick_color_or
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def _dish(length: float, width: float, depth: float, wall: float) -> trimesh.Trimesh:
    """A spoon's bowl: a shallow shell with a small flat bottom, stretched to an ellipse."""
    r = width / 2.0
    flat = 0.3 * r
    t = np.linspace(0.0, 0.5 * np.pi, 7)
    outer = [(flat + (r - flat) * np.sin(a), depth * (1.0 - np.cos(a))) for a in t]
    inner = [(flat + (r - wall - flat) * np.sin(a), wall + (depth - wall) * (1.0 - np.cos(a))) for a in t[::-1]]
    m = shapes.revolved([(0.0, 0.0), *outer, *inner, (0.0, wall)], 28)
    m.apply_scale((length / width, 1.0, 1.0))
    return m


def build_spoon(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    length = ctx.size(p["length"])
    bl, bw, depth = (ctx.size(v) for v in p["bowl"])
    neck_w, end_w, t = p["handle"]
    color = pick_color(ctx.rng, p["palette"])
    x0, x_end = -length / 2.0, length / 2.0
    bowl = shapes.translated(_dish(bl, bw, depth, p["wall"]), (x0 + bl / 2.0, 0.0, 0.0))
    x_s = x0 + bl - 0.004  # the handle starts over the bowl's back rim
    z_rim = depth - t
    x_peak = x_s + 0.25 * (x_end - x_s)
    handle = shapes.arched_strip(shapes.handle_keys(x_s, x_end, neck_w, end_w, t, t),
                           lambda xs: shapes.arch(xs, x_s, z_rim, x_peak, z_rim + p["rise"], x_end),
                           roundness=p.get("roundness", 0.45))
    return [ObjectPart("bowl", bowl, color), ObjectPart("handle", handle, color)]


SPOON = CategoryDef(
    name="spoon",
    description="Spoon lying on its back: an elliptical dish bowl and an arched handle resting on its end.",
    variants=(
        dict(name="tablespoon", length=0.195, bowl=(0.062, 0.041, 0.009), wall=0.0012, handle=(0.008, 0.024, 0.0025),
             rise=0.004, palette="metal", mass=0.045),
        dict(name="teaspoon", length=0.140, bowl=(0.045, 0.030, 0.006), wall=0.0010, handle=(0.006, 0.017, 0.0020),
             rise=0.003, palette="metal", mass=0.020),
        dict(name="soup_round", length=0.180, bowl=(0.052, 0.047, 0.010), wall=0.0012, handle=(0.008, 0.023, 0.0025),
             rise=0.004, palette="metal", mass=0.050),
        dict(name="wooden_cooking", length=0.300, bowl=(0.070, 0.052, 0.010), wall=0.0035,
             handle=(0.012, 0.016, 0.0085), rise=0.004, roundness=0.5, palette="wood", mass=0.035, friction=0.6),
        dict(name="serving", length=0.250, bowl=(0.082, 0.056, 0.014), wall=0.0014, handle=(0.010, 0.026, 0.0030),
             rise=0.005, palette="metal", mass=0.075),
        dict(name="plastic_disposable", length=0.165, bowl=(0.050, 0.034, 0.007), wall=0.0015,
             handle=(0.008, 0.016, 0.0025), rise=0.003, palette="plastic", mass=0.006, friction=0.45),
    ),
    build=build_spoon,
    extent_min=(0.130, 0.028, 0.006),
    extent_max=(0.320, 0.060, 0.025),
    mass_range=(0.003, 0.090),
    friction=0.4,
)


def build_fork(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    length = ctx.size(p["length"])
    n, tine_l, tine_w, gap = p["tines"]
    tine_l = ctx.size(tine_l)
    head_l = p["head_l"]
    neck_w, end_w, t = p["handle"]
    color = pick_color(ctx.rng, p["palette"])
    head_w = n * tine_w + (n - 1) * gap
    x0, x_end = -length / 2.0, length / 2.0
    x_root = x0 + tine_l
    x_neck = x_root + head_l
    x_peak = x_neck + 0.3 * (x_end - x_neck)

    def z_of(xs: np.ndarray) -> np.ndarray:
        return shapes.arch(xs, x_neck - 0.5 * head_l, 0.0, x_peak, p["rise"], x_end)

    keys = [(x_root - 0.002, head_w, t), (x_root + 0.4 * head_l, 0.97 * head_w, t)]
    keys += shapes.handle_keys(x_neck, x_end, neck_w, end_w, t, t)
    body = shapes.arched_strip(keys, z_of, n=18)
    tines = shapes.combine([
        shapes.flat_strip((x0, x0 + 0.2 * tine_l, x_root), y, (0.4 * tine_w, tine_w, tine_w), t / 2.0, t, 0.3, 2)
        for y in -head_w / 2.0 + tine_w / 2.0 + np.arange(n) * (tine_w + gap)
    ])
    parts = [ObjectPart("body", body, color), ObjectPart("tines", tines, color)]
    if p.get("grip"):
        grip_palette, grip_t = p["grip"]
        x_g = x_neck + 0.25 * (x_end - x_neck)
        keys = [(x_g, 1.15 * neck_w + 0.004, grip_t), (x_end - 0.1 * (x_end - x_g), 1.1 * end_w, grip_t),
                (x_end, 0.8 * end_w, grip_t)]
        parts.append(ObjectPart("grip", shapes.arched_strip(keys, z_of, n=10, roundness=0.5),
                                pick_color(ctx.rng, grip_palette)))
    return parts


FORK = CategoryDef(
    name="fork",
    description="Fork lying on its back: tines and head flat on the table, arched handle resting on its end.",
    variants=(
        dict(name="dinner", length=0.200, tines=(4, 0.036, 0.0028, 0.0022), head_l=0.022, handle=(0.007, 0.024, 0.0025),
             rise=0.008, palette="metal", mass=0.045),
        dict(name="salad", length=0.175, tines=(4, 0.030, 0.0025, 0.0020), head_l=0.020, handle=(0.006, 0.021, 0.0025),
             rise=0.007, palette="metal", mass=0.035),
        dict(name="cake", length=0.150, tines=(3, 0.026, 0.0030, 0.0022), head_l=0.016, handle=(0.006, 0.018, 0.0020),
             rise=0.005, palette="metal", mass=0.022),
        dict(name="serving", length=0.235, tines=(4, 0.045, 0.0035, 0.0028), head_l=0.026,
             handle=(0.008, 0.027, 0.0030), rise=0.009, palette="metal", mass=0.075),
        dict(name="plastic_disposable", length=0.165, tines=(4, 0.032, 0.0032, 0.0022), head_l=0.018,
             handle=(0.008, 0.016, 0.0025), rise=0.005, palette="plastic", mass=0.005, friction=0.45),
        dict(name="carving_two_tine", length=0.280, tines=(2, 0.070, 0.0045, 0.012), head_l=0.030,
             handle=(0.008, 0.018, 0.0040), rise=0.004, grip=("wood", 0.016), palette="metal", mass=0.120),
    ),
    build=build_fork,
    extent_min=(0.140, 0.014, 0.006),
    extent_max=(0.300, 0.035, 0.030),
    mass_range=(0.003, 0.160),
    friction=0.4,
)


def build_knife(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    blade_l, blade_w, blade_t = ctx.size(p["blade"][0]), ctx.size(p["blade"][1]), p["blade"][2]
    handle_l, handle_w, handle_t = ctx.size(p["handle"][0]), p["handle"][1], p["handle"][2]
    x0 = -(blade_l + handle_l) / 2.0
    x_b, x_end = x0 + blade_l, x0 + blade_l + handle_l
    if p["tip"] == "point":  # the edge curves up to the spine at the tip
        keys = [(x0, 0.05, 0.6), (x0 + 0.15 * blade_l, 0.45, 0.8), (x0 + 0.45 * blade_l, 0.85, 1.0),
                (x0 + 0.75 * blade_l, 1.0, 1.0), (x_b + 0.01, 1.0, 1.0)]
    else:
        keys = [(x0, 0.55, 0.8), (x0 + 0.06 * blade_l, 0.85, 1.0), (x0 + 0.2 * blade_l, 1.0, 1.0),
                (x_b + 0.01, 1.0, 1.0)]
    xs, w_frac, t_frac = shapes.keyframe_stations(keys, 12)
    w = blade_w * w_frac
    blade = shapes.flat_strip(xs, blade_w / 2.0 - w / 2.0, w, blade_t * t_frac / 2.0, blade_t * t_frac, 0.3)
    y_h = blade_w / 2.0 - 0.6 * handle_w  # handle sits towards the spine
    hx, hw, ht = shapes.keyframe_stations([
        (x_b, 0.9 * handle_w, handle_t), (x_b + 0.15 * handle_l, handle_w, handle_t),
        (x_end - 0.06 * handle_l, 1.05 * handle_w, handle_t), (x_end, 0.8 * handle_w, handle_t)], 10)
    handle = shapes.flat_strip(hx, y_h, hw, ht / 2.0, ht, 0.45)
    blade_color = pick_color(ctx.rng, "metal")
    parts = [ObjectPart("blade", blade, blade_color),
             ObjectPart("handle", handle, pick_color_or(ctx.rng, p.get("handle_palette"), blade_color))]
    if p.get("rivets"):
        rivets = shapes.combine([
            shapes.cylinder(0.0022, handle_t - 0.0005, handle_t + 0.0003, (x_b + f * handle_l, y_h), sections=12)
            for f in np.linspace(0.22, 0.78, p["rivets"])
        ])
        parts.append(ObjectPart("rivets", rivets, pick_color(ctx.rng, "metal"), collision=False))
    return parts


KNIFE = CategoryDef(
    name="knife",
    description="Knife lying flat: a thin blade (round or pointed tip, straight spine) and a thicker handle.",
    variants=(
        dict(name="table", blade=(0.100, 0.019, 0.0020), handle=(0.115, 0.019, 0.0090), tip="round", mass=0.060),
        dict(name="butter_spreader", blade=(0.070, 0.022, 0.0020), handle=(0.095, 0.017, 0.0100), tip="round",
             handle_palette="wood", mass=0.035),
        dict(name="steak", blade=(0.115, 0.018, 0.0020), handle=(0.110, 0.020, 0.0140), tip="point",
             handle_palette="wood", rivets=2, mass=0.075),
        dict(name="chef", blade=(0.200, 0.045, 0.0025), handle=(0.125, 0.024, 0.0200), tip="point",
             handle_palette="dark_metal", rivets=3, mass=0.200),
        dict(name="paring", blade=(0.085, 0.018, 0.0018), handle=(0.100, 0.020, 0.0150), tip="point",
             handle_palette="plastic", mass=0.055),
        dict(name="bread", blade=(0.210, 0.026, 0.0022), handle=(0.120, 0.024, 0.0200), tip="round",
             handle_palette="wood", rivets=3, mass=0.160),
    ),
    build=build_knife,
    extent_min=(0.150, 0.016, 0.008),
    extent_max=(0.345, 0.050, 0.022),
    mass_range=(0.020, 0.250),
    friction=0.4,
)


def build_spatula(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    blade_l, front_w, back_w, blade_t = p["blade"]
    blade_l, front_w = ctx.size(blade_l), ctx.size(front_w)
    neck_l, neck_w = p["neck"]
    handle_l, handle_w, handle_t = ctx.size(p["handle"][0]), p["handle"][1], p["handle"][2]
    x0 = -(blade_l + neck_l + handle_l) / 2.0
    x_bl, x_n = x0 + blade_l, x0 + blade_l + neck_l
    x_end = x_n + handle_l

    def z_of(xs: np.ndarray) -> np.ndarray:
        return shapes.arch(xs, x_bl, 0.0, x_n, p["rise"], x_end)

    corner = min(0.15 * front_w, 0.3 * blade_l) if p.get("round_front") else 0.004
    keys = [(x0, front_w - 2.0 * corner, blade_t), (x0 + corner, front_w, blade_t), (x_bl, back_w * front_w, blade_t),
            (x_bl + 0.3 * neck_l, neck_w, blade_t), (x_n + 0.02, neck_w, 0.5 * (blade_t + handle_t))]
    blade = shapes.arched_strip(keys, z_of, n=14, roundness=0.3)
    handle_keys = shapes.handle_keys(x_n, x_end, 0.9 * handle_w, handle_w, handle_t, handle_t)
    handle = shapes.arched_strip(handle_keys, z_of, n=12, roundness=0.5)
    blade_color = pick_color(ctx.rng, p["palette"])
    parts = [ObjectPart("blade", blade, blade_color),
             ObjectPart("handle", handle, pick_color_or(ctx.rng, p.get("handle_palette"), blade_color))]
    if p.get("slots"):
        n = p["slots"]
        ys = (np.arange(n) - (n - 1) / 2.0) * (0.65 * back_w * front_w / max(n - 1, 1))
        lo = np.column_stack([np.full(n, x0 + 0.22 * blade_l), ys - 0.0015, np.full(n, 0.0002)])
        hi = np.column_stack([np.full(n, x_bl - 0.15 * blade_l), ys + 0.0015, np.full(n, blade_t + 0.0003)])
        parts.append(ObjectPart("slots", shapes.boxes(lo, hi), pick_color(ctx.rng, "dark_metal"), collision=False))
    return parts


SPATULA = CategoryDef(
    name="spatula",
    description="Spatula or turner lying on its blade: flat blade, raised neck, handle resting on its end.",
    variants=(
        dict(name="nylon_turner", blade=(0.095, 0.080, 0.85, 0.0030), neck=(0.060, 0.018), handle=(0.150, 0.022, 0.012),
             rise=0.024, slots=4, palette="silicone", mass=0.065),
        dict(name="fish_slice", blade=(0.140, 0.070, 0.75, 0.0015), neck=(0.050, 0.016), handle=(0.140, 0.022, 0.014),
             rise=0.020, slots=5, palette="metal", handle_palette="wood", mass=0.090),
        dict(name="silicone_scraper", blade=(0.095, 0.055, 0.95, 0.0050), neck=(0.015, 0.020),
             handle=(0.170, 0.016, 0.010), rise=0.004, round_front=True, palette="silicone",
             handle_palette="plastic", mass=0.050, friction=0.7),
        dict(name="wooden_flat", blade=(0.085, 0.060, 0.90, 0.0060), neck=(0.030, 0.024), handle=(0.200, 0.024, 0.009),
             rise=0.006, round_front=True, palette="wood", mass=0.045, friction=0.6),
        dict(name="offset_icing", blade=(0.150, 0.030, 0.95, 0.0012), neck=(0.030, 0.012),
             handle=(0.110, 0.022, 0.014), rise=0.018, round_front=True, palette="metal",
             handle_palette="plastic", mass=0.055),
        dict(name="jar_mini", blade=(0.060, 0.030, 0.95, 0.0040), neck=(0.012, 0.012), handle=(0.140, 0.012, 0.008),
             rise=0.003, round_front=True, palette="silicone", handle_palette="plastic", mass=0.025, friction=0.7),
    ),
    build=build_spatula,
    extent_min=(0.200, 0.025, 0.007),
    extent_max=(0.350, 0.090, 0.045),
    mass_range=(0.015, 0.120),
    friction=0.5,
)

CATEGORY_DEFS = (SPOON, FORK, KNIFE, SPATULA)
