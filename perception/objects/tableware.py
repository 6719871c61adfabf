"""Generators for serving and drinking ware: glass, pitcher, paper cup, tray.

Glasses and pitchers are revolved vessels (:func:`shapes.vessel`); paper cups reuse the cup
generator of :mod:`kitchenware` with paper-cup sizes; trays are open containers of a
rectangular, round or oval outline, low enough to be taken by their rim.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.kitchenware import build_cup
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def build_glass(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    color = pick_color(ctx.rng, p.get("palette", "glass"), alpha=p.get("alpha", 0.35))
    if p.get("stem"):
        foot_r, stem_r, stem_h = p["stem"]
        bowl_r, rim_r, bowl_h = ctx.size(p["bowl"][0]), ctx.size(p["bowl"][1]), ctx.size(p["bowl"][2])
        prof = [(foot_r, 0.0), (foot_r, 0.002), (0.35 * foot_r, 0.006), (stem_r, 0.012), (stem_r, stem_h)]
        for f in np.linspace(0.08, 1.0, 9):  # a rounded bowl widening to bowl_r, closing to the rim
            z = stem_h + f * bowl_h
            if f <= 0.45:
                r = bowl_r * np.sin(0.5 * np.pi * f / 0.45)
            else:
                r = bowl_r + (rim_r - bowl_r) * ((f - 0.45) / 0.55) ** 1.5
            prof.append((max(r, stem_r), z))
        body = shapes.vessel(prof, p["wall"], stem_h + 0.2 * bowl_h, 32)
    else:
        rb, rt, h = ctx.size(p["r_bottom"]), ctx.size(p["r_top"]), ctx.size(p["height"])
        body = shapes.vessel(shapes.flared_profile(rb, rt, h, 0.003, 3), p["wall"], p["bottom"], 32)
    return [ObjectPart("body", body, color)]


GLASS = CategoryDef(
    name="glass",
    description="Drinking glass: tumbler, highball, rocks, pint, stemmed wine glass, champagne flute.",
    variants=(
        dict(name="water_tumbler", r_bottom=0.032, r_top=0.038, height=0.105, wall=0.0025, bottom=0.010, mass=0.26),
        dict(name="highball", r_bottom=0.029, r_top=0.031, height=0.150, wall=0.0025, bottom=0.014, mass=0.30),
        dict(name="rocks", r_bottom=0.041, r_top=0.043, height=0.085, wall=0.0040, bottom=0.018, mass=0.38),
        dict(name="pint", r_bottom=0.030, r_top=0.044, height=0.150, wall=0.0030, bottom=0.010, mass=0.42),
        dict(name="wine_stemmed", stem=(0.036, 0.0035, 0.075), bowl=(0.043, 0.034, 0.110), wall=0.0018, mass=0.17),
        dict(name="champagne_flute", stem=(0.034, 0.0032, 0.090), bowl=(0.027, 0.025, 0.135), wall=0.0016,
             mass=0.15),
    ),
    build=build_glass,
    extent_min=(0.055, 0.055, 0.080),
    extent_max=(0.092, 0.092, 0.240),
    mass_range=(0.10, 0.50),
    friction=0.4,
)


def build_pitcher(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Body from (radius, height-fraction) keys, a loop handle on +x and a pouring lip on -x."""
    h = ctx.size(p["height"])
    radial = ctx.size(1.0)
    keys = np.asarray(p["profile"], dtype=float)
    zs = np.linspace(0.0, 1.0, 10)
    rs = np.interp(zs, keys[:, 1], keys[:, 0]) * radial
    c = min(0.006, 0.5 * rs[0])
    prof = [(rs[0] - c, 0.0), (rs[0], c)] + [(r, z * h) for r, z in zip(rs[1:], zs[1:])]
    color = pick_color(ctx.rng, p["palette"], alpha=p.get("alpha", 1.0))
    wall = p["wall"]
    parts = [ObjectPart("body", shapes.vessel(prof, wall, p["bottom"], 32), color)]
    zl_f, zh_f, reach, thick, width = p["handle"]

    def wall_mid(z: float) -> float:
        return float(np.interp(z / h, zs, rs)) - wall / 2.0

    parts.append(ObjectPart("handle", shapes.loop_handle(wall_mid(zl_f * h), wall_mid(zh_f * h), zl_f * h, zh_f * h,
                                                         ctx.size(reach), thick, width, samples=20, sections=10),
                            color))
    lip_w, lip_l = p["lip"]
    parts.append(ObjectPart("spout", shapes.spout(rs[-1] - 0.001, h, lip_w, lip_l, 0.025), color))
    if p.get("rim_bead"):
        bead = shapes.translated(shapes.torus(rs[-1] - wall / 2.0, 0.002, 32, 8), (0.0, 0.0, h))
        parts.append(ObjectPart("rim", bead, pick_color(ctx.rng, "enamel_rim")))
    return parts


PITCHER = CategoryDef(
    name="pitcher",
    description="Pitcher or jug: revolved open body (bellied or tapered), loop handle and pouring lip.",
    variants=(
        dict(name="ceramic_jug", height=0.200, profile=((0.055, 0.0), (0.066, 0.35), (0.062, 0.75), (0.056, 1.0)),
             wall=0.005, bottom=0.008, handle=(0.30, 0.85, 0.035, 0.008, 0.011), lip=(0.045, 0.020),
             palette="ceramic", mass=0.95),
        dict(name="glass_water", height=0.230, profile=((0.050, 0.0), (0.060, 1.0)), wall=0.004, bottom=0.010,
             handle=(0.25, 0.85, 0.040, 0.008, 0.011), lip=(0.045, 0.022), palette="glass", alpha=0.4, mass=0.85,
             friction=0.45),
        dict(name="plastic_pitcher", height=0.240, profile=((0.055, 0.0), (0.064, 1.0)), wall=0.0025, bottom=0.003,
             handle=(0.25, 0.88, 0.040, 0.008, 0.012), lip=(0.050, 0.025), palette="plastic", mass=0.30,
             friction=0.5),
        dict(name="milk_creamer", height=0.090, profile=((0.029, 0.0), (0.035, 0.40), (0.030, 1.0)), wall=0.003,
             bottom=0.005, handle=(0.25, 0.85, 0.020, 0.004, 0.006), lip=(0.025, 0.012), palette="ceramic",
             mass=0.15),
        dict(name="carafe_handled", height=0.220, profile=((0.048, 0.0), (0.052, 0.45), (0.034, 0.85), (0.038, 1.0)),
             wall=0.004, bottom=0.008, handle=(0.40, 0.90, 0.030, 0.007, 0.010), lip=(0.030, 0.015),
             palette="glass", alpha=0.45, mass=0.55, friction=0.45),
        dict(name="enamel_bellied", height=0.180, profile=((0.050, 0.0), (0.068, 0.45), (0.052, 1.0)), wall=0.0015,
             bottom=0.002, handle=(0.30, 0.88, 0.035, 0.006, 0.010), lip=(0.040, 0.020), rim_bead=True,
             palette="enamel", mass=0.45),
    ),
    build=build_pitcher,
    extent_min=(0.090, 0.063, 0.085),
    extent_max=(0.215, 0.150, 0.260),
    mass_range=(0.10, 1.20),
    friction=0.55,
)


PAPER_CUP = CategoryDef(
    name="paper_cup",
    description="Disposable paper cup: tapered thin shell with a rolled rim, optional sleeve and lid.",
    variants=(
        dict(name="espresso_4oz", r_bottom=0.022, r_top=0.031, height=0.062, wall=0.0008, bottom=0.005,
             rim_bead=(0.0012, None), palette="paper_cup", chamfer=0.001, mass=0.005),
        dict(name="small_8oz", r_bottom=0.027, r_top=0.040, height=0.092, wall=0.0008, bottom=0.006,
             rim_bead=(0.0012, None), palette="paper_cup", chamfer=0.001, mass=0.009),
        dict(name="medium_12oz", r_bottom=0.029, r_top=0.045, height=0.112, wall=0.0008, bottom=0.006,
             rim_bead=(0.0013, None), palette="paper_cup", chamfer=0.001, mass=0.012),
        dict(name="large_16oz", r_bottom=0.030, r_top=0.045, height=0.135, wall=0.0009, bottom=0.006,
             rim_bead=(0.0013, None), palette="paper_cup", chamfer=0.001, mass=0.015),
        dict(name="ripple_sleeved_12oz", r_bottom=0.029, r_top=0.045, height=0.112, wall=0.0008, bottom=0.006,
             rim_bead=(0.0013, None), sleeve=(0.20, 0.70), palette="paper_cup", chamfer=0.001, mass=0.018),
        dict(name="takeaway_lid_12oz", r_bottom=0.029, r_top=0.045, height=0.112, wall=0.0008, bottom=0.006,
             lid=True, sleeve=(0.30, 0.65), palette="paper_cup", chamfer=0.001, mass=0.020),
    ),
    build=build_cup,
    extent_min=(0.058, 0.058, 0.058),
    extent_max=(0.098, 0.098, 0.145),
    mass_range=(0.003, 0.030),
    friction=0.5,
)


def _tray_outline(shape: str, corner: float) -> Any:
    if shape == "round":
        return lambda w, d: shapes.ellipse(w / 2.0, d / 2.0, 40)
    return lambda w, d: shapes.rounded_rectangle(w, d, corner, per_corner=5)


def build_tray(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    w, d, h = ctx.size(p["size"][0]), ctx.size(p["size"][1]), p["size"][2]
    outline = _tray_outline(p.get("shape", "rect"), p.get("corner", 0.02))
    color = pick_color(ctx.rng, p["palette"])
    z0 = p.get("legs", 0.0)
    tray = shapes.translated(shapes.open_container(outline, w, d, h, p["wall"], p["bottom"], p.get("flare", 1.0)),
                             (0.0, 0.0, z0))
    parts = [ObjectPart("tray", tray, color)]
    if p.get("end_handles"):  # raised end boards with a hand hole (dark inlay) at both short ends
        hh, t = p["end_handles"]
        boards, holes = [], []
        for sgn in (-1.0, 1.0):
            x_out = sgn * w / 2.0
            x_in = x_out - sgn * t
            boards.append(shapes.box_between((min(x_out, x_in), -0.4 * d, z0), (max(x_out, x_in), 0.4 * d, z0 + hh)))
            holes.append(shapes.box_between((min(x_out, x_in) - 0.0003, -0.06, z0 + hh - 0.032),
                                            (max(x_out, x_in) + 0.0003, 0.06, z0 + hh - 0.012)))
        parts.append(ObjectPart("handles", shapes.combine(boards), color))
        parts.append(ObjectPart("hand_holes", shapes.combine(holes), pick_color(ctx.rng, "dark_metal"),
                                collision=False))
    if z0 > 0:  # folded legs: four feet under the corners
        fx, fy = 0.5 * w - 0.04, 0.5 * d - 0.04
        lo = np.array([[sx * fx - 0.015, sy * fy - 0.015, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
        parts.append(ObjectPart("feet", shapes.boxes(lo, lo + np.array([0.03, 0.03, z0 + 0.002])),
                                pick_color(ctx.rng, p["palette"])))
    return parts


TRAY = CategoryDef(
    name="tray",
    description="Serving tray: low open container (rectangular, round, with end handles or folding feet).",
    variants=(
        dict(name="wooden_serving", size=(0.450, 0.320, 0.035), wall=0.008, bottom=0.008, palette="wood", mass=0.90,
             friction=0.6),
        dict(name="cafeteria_plastic", size=(0.360, 0.270, 0.020), wall=0.004, bottom=0.003, flare=1.03,
             corner=0.03, palette="plastic", mass=0.35, friction=0.5),
        dict(name="round_metal", size=(0.360, 0.360, 0.020), shape="round", wall=0.0015, bottom=0.0012,
             flare=1.02, palette="metal", mass=0.45, friction=0.4),
        dict(name="tea_end_handles", size=(0.420, 0.280, 0.030), wall=0.007, bottom=0.007,
             end_handles=(0.065, 0.010), palette="wood", mass=1.00, friction=0.6),
        dict(name="vanity_small", size=(0.250, 0.150, 0.025), wall=0.005, bottom=0.005, corner=0.01,
             palette="ceramic", mass=0.35),
        dict(name="breakfast_folded_legs", size=(0.500, 0.320, 0.040), wall=0.008, bottom=0.008, legs=0.025,
             end_handles=(0.070, 0.010), palette="wood", mass=1.30, friction=0.6),
    ),
    build=build_tray,
    extent_min=(0.240, 0.140, 0.018),
    extent_max=(0.520, 0.385, 0.100),
    mass_range=(0.20, 1.60),
    friction=0.5,
)

CATEGORY_DEFS = (GLASS, PITCHER, PAPER_CUP, TRAY)
