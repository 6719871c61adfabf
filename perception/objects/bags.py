"""Generators for things carried out of the house: backpack, shoulder bag, plastic bag, umbrella.

Bag bodies are soft convex blobs (:func:`shapes.superellipsoid`) with flat-swept straps and
handles (:func:`shapes.tube` with a wide, thin section) that the gripper can take. Umbrellas
lie on their side: the furled canopy is an octagon (its folds), so it rests on a flat and
does not roll; a crook handle lies flat on the table beside it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def _arch_strap(x0: float, x1: float, y: float, z: float, rise: float, thick: float, width: float,
                hint: tuple[float, float, float] = (0.0, 1.0, 0.0)) -> trimesh.Trimesh:
    """A flat strap or handle arching from (x0, y, z) over to (x1, y, z), ``rise`` high; its
    ends dip below ``z`` so they sink into the bag."""
    a = np.linspace(0.0, np.pi, 18)
    path = np.column_stack([(x0 + x1) / 2.0 - (x1 - x0) / 2.0 * np.cos(a), np.full(len(a), y),
                            z + rise * np.sin(a) - 0.01 * (1.0 - np.sin(a))])
    return shapes.tube(path, thick, width, sections=8, binormal_hint=hint)


def build_backpack(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Built standing (back panel towards +y), then laid on its back for the lying variants."""
    w, d, h = (ctx.size(v) for v in p["size"])
    color = pick_color(ctx.rng, p["palette"])
    trim = pick_color(ctx.rng, p.get("trim_palette", "fabric"))
    body = shapes.superellipsoid((w, d, h), 0.35, 0.4, n_lat=10, n_lon=24, flat_bottom=0.5)
    pocket = shapes.translated(shapes.superellipsoid((0.8 * w, 0.35 * d, 0.45 * h), 0.4, 0.5, n_lat=6, n_lon=16,
                                                     flat_bottom=0.3), (0.0, -0.42 * d, 0.06 * h))
    parts = [ObjectPart("body", body, color), ObjectPart("pocket", pocket, trim)]
    parts.append(ObjectPart("handle", _arch_strap(-0.04, 0.04, 0.1 * d, h - 0.008, 0.03, 0.005, 0.012), trim))
    straps = []
    zs = np.linspace(0.9 * h, 0.08 * h, 14)
    f = (0.9 * h - zs) / (0.82 * h)  # 0 at the top anchor, 1 at the bottom anchor
    ys = 0.5 * d - 0.012 + 0.02 * (shapes.smooth_step(f / 0.12) - shapes.smooth_step((f - 0.85) / 0.15))
    for sx in (-1.0, 1.0):  # shoulder straps lying flat along the back panel between two anchors
        path = np.column_stack([sx * w * (0.22 + 0.12 * f), ys, zs])
        straps.append(shapes.tube(path, 0.005, 0.028, sections=8, binormal_hint=(1.0, 0.0, 0.0)))
    parts.append(ObjectPart("straps", shapes.combine(straps), trim))
    if p.get("roll_top"):
        roll = shapes.rotated(shapes.cylinder(0.03, -0.45 * w, 0.45 * w, sections=12), np.pi / 2.0, (0.0, 1.0, 0.0))
        parts.append(ObjectPart("roll_top", shapes.translated(roll, (0.0, 0.0, h - 0.02)), color))
    if p.get("lying"):  # on its back: +y (back panel and straps) turns to -z
        parts = shapes.rotated_parts(parts, -np.pi / 2.0, (1.0, 0.0, 0.0))
    return parts


BACKPACK = CategoryDef(
    name="backpack",
    description="Backpack standing or lying on its back: soft body, front pocket, grab handle, shoulder straps.",
    variants=(
        dict(name="daypack_standing", size=(0.300, 0.160, 0.440), palette="fabric", mass=0.80),
        dict(name="daypack_lying", size=(0.300, 0.160, 0.440), lying=True, palette="fabric", mass=0.80),
        dict(name="school_boxy", size=(0.320, 0.180, 0.420), palette="fabric", mass=0.90),
        dict(name="laptop_slim", size=(0.300, 0.120, 0.450), palette="fabric", trim_palette="leather", mass=1.00),
        dict(name="mini_leather", size=(0.240, 0.110, 0.300), palette="leather", mass=0.45),
        dict(name="roll_top_lying", size=(0.300, 0.150, 0.480), roll_top=True, lying=True, palette="fabric",
             mass=0.90),
    ),
    build=build_backpack,
    extent_min=(0.225, 0.120, 0.150),
    extent_max=(0.345, 0.540, 0.510),
    mass_range=(0.30, 1.40),
    friction=0.7,
)


def build_shoulder_bag(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    w, d, h = (ctx.size(v) for v in p["size"])
    taper = p.get("taper", 0.0)

    def narrower_top(v: np.ndarray) -> np.ndarray:
        v = v.copy()
        v[:, 0] *= 1.0 - taper * v[:, 2] / h
        return v

    body = shapes.superellipsoid((w, d, h), 0.3, p.get("e_horizontal", 0.35), n_lat=10, n_lon=24, flat_bottom=0.6,
                                 warp=narrower_top)
    color = pick_color(ctx.rng, p["palette"])
    parts = [ObjectPart("body", body, color)]
    strap_color = pick_color(ctx.rng, p.get("strap_palette", p["palette"]))
    top_w = w * (1.0 - taper)
    straps = []
    if p.get("strap"):  # a shoulder strap arching over the top, rooted in both sides
        straps.append(_arch_strap(-0.45 * top_w, 0.45 * top_w, 0.0, h - 0.01, p["strap"], 0.003, 0.018))
    if p.get("handles"):  # two short handles, at the front and back
        for y in (-0.25 * d, 0.25 * d):
            straps.append(_arch_strap(-0.22 * top_w, 0.22 * top_w, y, h - 0.01, p["handles"], 0.006, 0.010))
    parts.append(ObjectPart("strap", shapes.combine(straps), strap_color))
    if p.get("flap"):
        flap = shapes.box_between((-0.46 * top_w, -0.5 * d - 0.002, 0.4 * h),
                                  (0.46 * top_w, -0.5 * d + 0.02, h + 0.003))
        parts.append(ObjectPart("flap", flap, strap_color, collision=False))
    return parts


SHOULDER_BAG = CategoryDef(
    name="shoulder_bag",
    description="Shoulder bag standing on its base: soft body, shoulder strap and/or handles, optional flap.",
    variants=(
        dict(name="messenger", size=(0.360, 0.110, 0.280), strap=0.20, flap=True, palette="fabric",
             strap_palette="rubber", mass=0.70),
        dict(name="tote", size=(0.380, 0.130, 0.320), taper=-0.15, handles=0.20, palette="fabric", mass=0.40),
        dict(name="crossbody_small", size=(0.220, 0.070, 0.160), strap=0.14, flap=True, palette="leather",
             mass=0.30),
        dict(name="handbag", size=(0.300, 0.130, 0.220), taper=0.2, handles=0.10, palette="leather", mass=0.60),
        dict(name="laptop_bag", size=(0.400, 0.080, 0.300), strap=0.18, handles=0.08, palette="fabric",
             strap_palette="rubber", mass=0.90),
        dict(name="bucket_bag", size=(0.230, 0.200, 0.260), e_horizontal=1.0, taper=0.1, strap=0.16,
             palette="leather", mass=0.45),
    ),
    build=build_shoulder_bag,
    extent_min=(0.210, 0.065, 0.230),
    extent_max=(0.460, 0.210, 0.560),
    mass_range=(0.15, 1.20),
    friction=0.7,
)


def build_plastic_bag(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    kind = p["kind"]
    size = tuple(ctx.size(v) for v in p["size"])
    color = pick_color(ctx.rng, p["palette"], alpha=p.get("alpha", 1.0))
    if kind == "flat":
        outline = lambda a, b: shapes.rounded_rectangle(a, b, 0.006, per_corner=3)  # noqa: E731
        parts = [ObjectPart("bag", shapes.beveled_slab(outline, *size, 0.4 * size[2]), color)]
        if p.get("zip"):
            x = size[0] / 2.0 - 0.02
            zip_band = shapes.box_between((x - 0.004, -size[1] / 2.0 + 0.003, 0.3 * size[2]),
                                          (x + 0.004, size[1] / 2.0 - 0.003, size[2] + 0.0004))
            parts.append(ObjectPart("zip", zip_band, pick_color(ctx.rng, "plastic"), collision=False))
        return parts
    # crumpled or filled: a lumpy blob whose lumps come from the seed
    body = shapes.superellipsoid(size, p.get("e_vertical", 0.7), p.get("e_horizontal", 0.7), n_lat=8, n_lon=16,
                                 flat_bottom=p.get("flat_bottom", 0.4), noise=p["crumple"], rng=ctx.rng)
    parts = [ObjectPart("bag", body, color)]
    w, d, h = size
    if kind == "handles":  # a filled carrier bag: two loop handles at the sides
        handles = [_arch_strap(sx * 0.30 * w - 0.05, sx * 0.30 * w + 0.05, 0.0, h - 0.015, 0.10, 0.003, 0.014,
                               hint=(0.0, 1.0, 0.0)) for sx in (-1.0, 1.0)]
        parts.append(ObjectPart("handles", shapes.combine(handles), color))
    elif kind in ("knotted", "tied"):
        neck_h = p["neck"]
        neck = shapes.revolved([(0.0, h - 0.03), (0.06 * w + 0.01, h - 0.03), (0.012, h + neck_h), (0.0, h + neck_h)],
                               12)
        knot = shapes.superellipsoid((0.05, 0.035, 0.03), 0.9, 0.9, n_lat=5, n_lon=10)
        ears = shapes.combine([shapes.translated(shapes.rotated(knot, sx * 0.5, (0.0, 1.0, 0.0)),
                                                 (sx * 0.018, 0.0, h + neck_h - 0.01)) for sx in (-1.0, 1.0)])
        parts.append(ObjectPart("knot", shapes.combine([neck, ears]), color))
    return parts


PLASTIC_BAG = CategoryDef(
    name="plastic_bag",
    description="Plastic bag: crumpled slab, folded flat, zip bag, filled carrier with handles, knotted or tied.",
    variants=(
        dict(name="crumpled_flat", kind="crumpled", size=(0.300, 0.220, 0.045), crumple=0.15, e_vertical=0.8,
             palette="bag_plastic", mass=0.010),
        dict(name="folded_flat", kind="flat", size=(0.200, 0.120, 0.008), palette="bag_plastic", mass=0.010),
        dict(name="filled_carrier", kind="handles", size=(0.280, 0.150, 0.280), crumple=0.04, flat_bottom=0.6,
             palette="bag_plastic", mass=0.50),
        dict(name="knotted_ball", kind="knotted", size=(0.140, 0.120, 0.100), crumple=0.10, neck=0.025,
             palette="bag_plastic", mass=0.020),
        dict(name="zip_lock", kind="flat", size=(0.270, 0.280, 0.006), zip=True, palette="clear_plastic", alpha=0.5,
             mass=0.008),
        dict(name="tied_filled", kind="tied", size=(0.220, 0.180, 0.250), crumple=0.05, flat_bottom=0.6, neck=0.06,
             palette="bag_plastic", mass=0.80),
    ),
    build=build_plastic_bag,
    extent_min=(0.130, 0.110, 0.005),
    extent_max=(0.370, 0.300, 0.400),
    mass_range=(0.004, 1.00),
    friction=0.5,
)

_FOLDS = 8  # the furled canopy's section: one flat per gore pair


def build_umbrella(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Built along +z from the tip and laid along -x (tip at x = 0); the crook lies flat."""
    can_l, r = ctx.size(p["canopy"][0]), ctx.size(p["canopy"][1])
    tip_l = 0.03
    shaft_l, shaft_r = p["shaft"]
    z0, z1 = tip_l, tip_l + can_l
    s = np.array([0.0, 0.1, 0.25, 0.4, 0.55, 0.9, 0.96, 1.0])
    radii = np.array([0.006, 0.35 * r, 0.65 * r, 0.92 * r, r, r, 0.8 * r, shaft_r + 0.004])
    prof = [(0.0, z0)] + [(rr, z0 + f * can_l) for rr, f in zip(radii, s)] + [(0.0, z1)]
    canopy = shapes.revolved_rod(prof, _FOLDS)
    tip = shapes.revolved_rod([(0.0, -0.001), (0.002, -0.001), (0.005, tip_l + 0.002), (0.0, tip_l + 0.002)], _FOLDS)
    z2 = z1 + shaft_l
    shaft = shapes.revolved_rod([(0.0, z1 - 0.01), (shaft_r, z1 - 0.01), (shaft_r, z2), (0.0, z2)], _FOLDS)
    color = pick_color(ctx.rng, p["palette"])
    metal = pick_color(ctx.rng, "metal")
    handle_color = pick_color(ctx.rng, p.get("handle_palette", "wood"))
    parts = [ObjectPart("canopy", canopy, color), ObjectPart("tip", tip, metal), ObjectPart("shaft", shaft, metal)]
    floor = -r * np.cos(np.pi / _FOLDS)  # the canopy's flat, where the umbrella rests
    if p["handle"] == "crook":
        hr, bend = p["crook"]
        straight = np.linspace(0.0, 1.0, 6)
        x_s = -z2 + 0.01
        path = [(x_s - 0.05 * f, 0.0, (floor + hr) * f) for f in straight]
        a = np.linspace(0.0, np.pi, 14)[1:]
        x_b = x_s - 0.05
        path += [(x_b - bend * np.sin(t), bend * (1.0 - np.cos(t)), floor + hr) for t in a]
        handle = shapes.tube(np.asarray(path), hr, sections=10, binormal_hint=(0.0, 0.0, 1.0))
    else:
        grip_l, grip_r = p["grip"]
        handle = shapes.revolved_rod([(0.0, z2 - 0.02), (grip_r, z2 - 0.02), (grip_r, z2 + grip_l - 0.008),
                                      (grip_r - 0.006, z2 + grip_l), (0.0, z2 + grip_l)], _FOLDS)
    parts.append(ObjectPart("handle", handle, handle_color))
    if p.get("strap"):  # the closing strap's patch on top of the furled canopy
        x_c = -(z0 + 0.55 * can_l)
        patch = shapes.box_between((x_c - 0.012, -0.012, 0.0), (x_c + 0.012, 0.012, 0.96 * r + 0.001))
        parts.append(ObjectPart("strap", patch, pick_color(ctx.rng, p["strap"]), collision=False))
    # lie down as gravity would: on the tip and the canopy, or the canopy and the handle
    return shapes.settled(parts)


UMBRELLA = CategoryDef(
    name="umbrella",
    description="Folded umbrella lying on its side: octagonal furled canopy, tip, shaft, crook or straight grip.",
    variants=(
        dict(name="stick_classic", canopy=(0.600, 0.032), shaft=(0.180, 0.006), handle="crook", crook=(0.011, 0.045),
             palette="fabric", mass=0.45),
        dict(name="stick_kids", canopy=(0.440, 0.026), shaft=(0.120, 0.005), handle="crook", crook=(0.010, 0.035),
             palette="plastic", handle_palette="plastic", mass=0.25),
        dict(name="golf_straight", canopy=(0.650, 0.040), shaft=(0.150, 0.007), handle="grip", grip=(0.110, 0.016),
             palette="fabric", handle_palette="rubber", mass=0.60),
        dict(name="compact_folding", canopy=(0.190, 0.030), shaft=(0.010, 0.007), handle="grip", grip=(0.080, 0.015),
             palette="fabric", handle_palette="rubber", mass=0.33),
        dict(name="mini_capsule", canopy=(0.120, 0.028), shaft=(0.005, 0.007), handle="grip", grip=(0.050, 0.018),
             palette="fabric", handle_palette="plastic", mass=0.20),
        dict(name="compact_with_strap", canopy=(0.200, 0.032), shaft=(0.010, 0.007), handle="grip",
             grip=(0.090, 0.017), strap="fabric", palette="fabric", handle_palette="rubber", mass=0.40),
    ),
    build=build_umbrella,
    extent_min=(0.190, 0.045, 0.042),
    extent_max=(0.980, 0.140, 0.085),
    mass_range=(0.15, 0.80),
    friction=0.6,
)

CATEGORY_DEFS = (BACKPACK, SHOULDER_BAG, PLASTIC_BAG, UMBRELLA)
