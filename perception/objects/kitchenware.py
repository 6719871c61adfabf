"""Generators for vessels and tableware: mug, cup, bottle, bowl, plate.

All are revolved (radius, z) profiles about the z axis; handles are capped tubes swept along a
half-ellipse whose ends sit inside the wall (:func:`shapes.loop_handle`). Sizes are real-world (metres) and masses are of
the object as found on a desk or table (bottles full).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def _vessel_with_handle(
    p: Mapping[str, Any], ctx: BuildContext, palette: str, alpha: float = 1.0
) -> tuple[list[ObjectPart], tuple[float, float, float]]:
    """Shared by mugs and cups: a tapered shell, an optional handle and rim bead.

    Returns the parts and the jittered (bottom radius, top radius, height)."""
    radial = ctx.size(1.0)
    rb, rt, height = p["r_bottom"] * radial, p["r_top"] * radial, ctx.size(p["height"])
    wall, bottom = p["wall"], p["bottom"]
    body = shapes.cup_shell(rb, rt, height, wall, bottom, sections=64, chamfer=p.get("chamfer", 0.002))
    color = pick_color(ctx.rng, palette, alpha=alpha)
    parts = [ObjectPart("body", body, color)]
    if p.get("handle"):
        zl_f, zh_f, reach, thick, width = p["handle"]
        zl, zh = zl_f * height, zh_f * height

        def wall_mid(z: float) -> float:
            return rb + (rt - rb) * z / height - wall / 2.0

        parts.append(
            ObjectPart("handle", shapes.loop_handle(wall_mid(zl), wall_mid(zh), zl, zh, ctx.size(reach), thick, width), color)
        )
    if p.get("rim_bead"):
        bead_r, bead_palette = p["rim_bead"]
        bead = shapes.translated(shapes.torus(rt - wall / 2.0, bead_r, 64, 10), (0.0, 0.0, height))
        bead_color = color if bead_palette is None else pick_color(ctx.rng, bead_palette)
        parts.append(ObjectPart("rim", bead, bead_color))
    return parts, (rb, rt, height)


def build_mug(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    return _vessel_with_handle(p, ctx, p.get("palette", "ceramic"))[0]


MUG = CategoryDef(
    name="mug",
    description="Drinking mug: revolved ceramic shell with a swept handle (separate part).",
    variants=(
        dict(name="classic", r_bottom=0.039, r_top=0.040, height=0.095, wall=0.004, bottom=0.007,
             handle=(0.25, 0.80, 0.026, 0.005, 0.0065), mass=0.32),
        dict(name="tall_latte", r_bottom=0.040, r_top=0.043, height=0.118, wall=0.004, bottom=0.008,
             handle=(0.22, 0.80, 0.028, 0.005, 0.007), mass=0.38),
        dict(name="small", r_bottom=0.032, r_top=0.033, height=0.072, wall=0.0035, bottom=0.006,
             handle=(0.25, 0.78, 0.020, 0.0045, 0.0055), mass=0.20),
        dict(name="wide", r_bottom=0.046, r_top=0.048, height=0.088, wall=0.0045, bottom=0.008,
             handle=(0.25, 0.80, 0.027, 0.0055, 0.007), mass=0.40),
        dict(name="tapered", r_bottom=0.034, r_top=0.045, height=0.100, wall=0.004, bottom=0.007,
             handle=(0.28, 0.80, 0.026, 0.005, 0.0065), mass=0.33),
        dict(name="enamel_camping", r_bottom=0.043, r_top=0.044, height=0.085, wall=0.0015, bottom=0.002,
             handle=(0.30, 0.88, 0.024, 0.004, 0.008), rim_bead=(0.0018, "enamel_rim"),
             palette="enamel", chamfer=0.004, mass=0.20),
    ),
    build=build_mug,
    extent_min=(0.085, 0.060, 0.065),
    extent_max=(0.150, 0.105, 0.130),
    mass_range=(0.15, 0.50),
    friction=0.6,
)


def build_cup(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    parts, (rb, rt, height) = _vessel_with_handle(p, ctx, p["palette"], alpha=p.get("alpha", 1.0))
    if p.get("lid"):
        lid = shapes.revolved(
            [(0.0, height - 0.005), (rt + 0.0015, height - 0.005), (rt + 0.0015, height + 0.004),
             (rt - 0.004, height + 0.006), (rt - 0.006, height + 0.012), (0.0, height + 0.012)],
            sections=64,
        )
        parts.append(ObjectPart("lid", lid, pick_color(ctx.rng, "white")))
    if p.get("sleeve"):
        z0, z1 = p["sleeve"][0] * height, p["sleeve"][1] * height

        def r_at(z: float) -> float:
            return rb + (rt - rb) * z / height

        sleeve = shapes.revolved(
            [(r_at(z0) - 0.0005, z0), (r_at(z0) + 0.0012, z0), (r_at(z1) + 0.0012, z1),
             (r_at(z1) - 0.0005, z1), (r_at(z0) - 0.0005, z0)],
            sections=64,
        )
        parts.append(ObjectPart("sleeve", sleeve, pick_color(ctx.rng, "cardboard"), collision=False))
    return parts


CUP = CategoryDef(
    name="cup",
    description="Drinking cup: paper cup, tumbler, glass, teacup, espresso cup, takeaway cup.",
    variants=(
        dict(name="paper_cup", r_bottom=0.026, r_top=0.040, height=0.095, wall=0.0008, bottom=0.006,
             rim_bead=(0.0012, None), palette="paper_cup", chamfer=0.001, mass=0.012, friction=0.5),
        dict(name="plastic_tumbler", r_bottom=0.030, r_top=0.041, height=0.110, wall=0.0015, bottom=0.003,
             palette="clear_plastic", alpha=0.6, chamfer=0.0015, mass=0.025, friction=0.4),
        dict(name="glass_tumbler", r_bottom=0.032, r_top=0.036, height=0.100, wall=0.003, bottom=0.012,
             palette="glass", alpha=0.35, chamfer=0.002, mass=0.25, friction=0.4),
        dict(name="teacup", r_bottom=0.024, r_top=0.045, height=0.062, wall=0.003, bottom=0.005,
             handle=(0.35, 0.85, 0.020, 0.0035, 0.0045), palette="ceramic", mass=0.15),
        dict(name="espresso", r_bottom=0.026, r_top=0.031, height=0.058, wall=0.004, bottom=0.006,
             handle=(0.30, 0.80, 0.014, 0.0035, 0.0045), palette="ceramic", mass=0.09),
        dict(name="takeaway_with_lid", r_bottom=0.028, r_top=0.044, height=0.120, wall=0.0008, bottom=0.006,
             lid=True, sleeve=(0.30, 0.65), palette="paper_cup", chamfer=0.001, mass=0.02, friction=0.5),
    ),
    build=build_cup,
    extent_min=(0.050, 0.050, 0.050),
    extent_max=(0.125, 0.100, 0.140),
    mass_range=(0.005, 0.35),
    friction=0.55,
)


def build_bottle(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    r = ctx.size(p["radius"])
    body_h, sh_h = ctx.size(p["body_h"]), p["shoulder_h"]
    neck_r, neck_h = p["neck_r"], p["neck_h"]
    f = min(0.004, 0.15 * r)
    prof = [(0.0, 0.0), (r - f, 0.0), (r, f), (r, body_h)]
    for s in np.linspace(0.0, 1.0, 12)[1:]:
        prof.append((neck_r + (r - neck_r) * (1.0 + np.cos(np.pi * s)) / 2.0, body_h + s * sh_h))
    top = body_h + sh_h + neck_h
    prof += [(neck_r, top), (0.0, top)]
    body = shapes.revolved(prof, sections=48)
    parts = [ObjectPart("body", body, pick_color(ctx.rng, p["palette"], alpha=p.get("alpha", 1.0)))]
    cap_r, cap_h, cap_palette = p["cap"]
    cap = shapes.cylinder(cap_r, top - 0.7 * cap_h, top + 0.3 * cap_h, sections=32)
    parts.append(ObjectPart("cap", cap, pick_color(ctx.rng, cap_palette)))
    if p.get("label"):
        z0, z1, label_palette = p["label"]
        label = shapes.ring(r - 0.0005, r + 0.0006, z0 * body_h, z1 * body_h, sections=48)
        parts.append(ObjectPart("label", label, pick_color(ctx.rng, label_palette), collision=False))
    return parts


BOTTLE = CategoryDef(
    name="bottle",
    description="Bottle standing upright: revolved body with shoulder and neck, a cap and a label.",
    variants=(
        dict(name="water_500ml", radius=0.0325, body_h=0.150, shoulder_h=0.030, neck_r=0.0135, neck_h=0.015,
             cap=(0.015, 0.012, "plastic"), label=(0.35, 0.70, "print"), palette="clear_plastic", alpha=0.5,
             mass=0.52, friction=0.45),
        dict(name="wine_750ml", radius=0.037, body_h=0.170, shoulder_h=0.055, neck_r=0.0145, neck_h=0.075,
             cap=(0.0155, 0.045, "dark_metal"), label=(0.25, 0.60, "pages"), palette="bottle_glass", alpha=0.85,
             mass=1.25, friction=0.4),
        dict(name="glass_soda_330ml", radius=0.030, body_h=0.110, shoulder_h=0.050, neck_r=0.013, neck_h=0.040,
             cap=(0.0145, 0.008, "metal"), label=(0.30, 0.65, "print"), palette="glass", alpha=0.5,
             mass=0.55, friction=0.4),
        dict(name="steel_sports", radius=0.036, body_h=0.190, shoulder_h=0.012, neck_r=0.029, neck_h=0.005,
             cap=(0.031, 0.035, "plastic"), palette="metal", mass=0.45, friction=0.45),
        dict(name="juice_1l", radius=0.042, body_h=0.180, shoulder_h=0.040, neck_r=0.020, neck_h=0.015,
             cap=(0.0215, 0.014, "plastic"), label=(0.25, 0.75, "print"), palette="clear_plastic", alpha=0.6,
             mass=1.05, friction=0.45),
        dict(name="beer_330ml", radius=0.030, body_h=0.130, shoulder_h=0.035, neck_r=0.012, neck_h=0.055,
             cap=(0.0135, 0.007, "metal"), label=(0.30, 0.65, "pages"), palette="bottle_glass", alpha=0.9,
             mass=0.58, friction=0.4),
    ),
    build=build_bottle,
    extent_min=(0.050, 0.050, 0.150),
    extent_max=(0.095, 0.095, 0.335),
    mass_range=(0.25, 1.60),
    friction=0.45,
)


def build_bowl(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    r, h = ctx.size(p["radius"]), ctx.size(p["height"])
    rf, foot, wall, tb = p["foot_frac"] * r, p["foot_h"], p["wall"], p["bottom"]
    theta = np.linspace(0.0, 0.5 * np.pi, 16)
    outer = [(rf + (r - rf) * np.sin(t), foot + (h - foot) * (1.0 - np.cos(t))) for t in theta]
    inner = [(rf - wall + (r - rf) * np.sin(t), foot + tb + (h - foot - tb) * (1.0 - np.cos(t))) for t in theta]
    prof = [(0.0, 0.0), (rf, 0.0)] + outer + [(r - wall, h)] + inner[::-1][1:] + [(0.0, foot + tb)]
    body = shapes.revolved(prof, sections=64)
    return [ObjectPart("body", body, pick_color(ctx.rng, p["palette"]))]


BOWL = CategoryDef(
    name="bowl",
    description="Bowl: revolved shell with a rounded wall on a foot.",
    variants=(
        dict(name="cereal", radius=0.080, height=0.065, foot_frac=0.42, foot_h=0.006, wall=0.005, bottom=0.005,
             palette="ceramic", mass=0.35),
        dict(name="soup_wide", radius=0.095, height=0.058, foot_frac=0.45, foot_h=0.007, wall=0.005, bottom=0.005,
             palette="ceramic", mass=0.45),
        dict(name="dessert_small", radius=0.060, height=0.045, foot_frac=0.45, foot_h=0.005, wall=0.004,
             bottom=0.004, palette="ceramic", mass=0.18),
        dict(name="noodle_deep", radius=0.095, height=0.085, foot_frac=0.38, foot_h=0.008, wall=0.005,
             bottom=0.006, palette="ceramic", mass=0.60),
        dict(name="plastic_salad", radius=0.120, height=0.080, foot_frac=0.45, foot_h=0.004, wall=0.003,
             bottom=0.003, palette="plastic", mass=0.30, friction=0.45),
        dict(name="wooden_shallow", radius=0.085, height=0.050, foot_frac=0.55, foot_h=0.006, wall=0.007,
             bottom=0.007, palette="wood", mass=0.30, friction=0.6),
    ),
    build=build_bowl,
    extent_min=(0.110, 0.110, 0.040),
    extent_max=(0.250, 0.250, 0.090),
    mass_range=(0.10, 0.80),
    friction=0.55,
)


def build_plate(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    r, h, t = ctx.size(p["radius"]), ctx.size(p["height"]), p["thick"]
    rw = p["well_frac"] * r
    prof = [(0.0, 0.0), (rw, 0.0), (r, h - t), (r, h), (rw, t), (0.0, t)]
    sections = int(p.get("sections", 64))
    body = shapes.revolved(prof, sections=sections)
    if sections < 16:
        # Polygonal plates: turn a flat edge (not a corner) towards +x.
        body = shapes.rotated(body, np.pi / sections, (0.0, 0.0, 1.0))
    return [ObjectPart("body", body, pick_color(ctx.rng, p["palette"]))]


PLATE = CategoryDef(
    name="plate",
    description="Plate: revolved flat well rising to a rim (round, square or octagonal).",
    variants=(
        dict(name="dinner", radius=0.135, height=0.022, thick=0.005, well_frac=0.68, palette="ceramic", mass=0.55),
        dict(name="side", radius=0.100, height=0.018, thick=0.0045, well_frac=0.65, palette="ceramic", mass=0.30),
        dict(name="soup_deep", radius=0.115, height=0.036, thick=0.005, well_frac=0.55, palette="ceramic",
             mass=0.50),
        dict(name="square", radius=0.135, height=0.020, thick=0.005, well_frac=0.70, sections=4,
             palette="ceramic", mass=0.50),
        dict(name="paper", radius=0.115, height=0.016, thick=0.0012, well_frac=0.70, palette="white",
             mass=0.015, friction=0.5),
        dict(name="octagonal", radius=0.120, height=0.020, thick=0.005, well_frac=0.66, sections=8,
             palette="ceramic", mass=0.42),
    ),
    build=build_plate,
    extent_min=(0.150, 0.150, 0.012),
    extent_max=(0.285, 0.285, 0.040),
    mass_range=(0.010, 0.80),
    friction=0.5,
)

CATEGORY_DEFS = (MUG, CUP, BOTTLE, BOWL, PLATE)
