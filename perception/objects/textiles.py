"""Generators for soft goods: napkin, towel, cushion.

Cloth is simulated as rigid, so each piece has the shape it has when lying folded (a soft
slab with rounded edges), rolled (a polygonal roll that lies on a flat, so it does not roll
away) or stuffed (a pinched superellipsoid, flattened where it rests). Hems and stripes are
inlays without collision.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart

_ROLL_SECTIONS = 10


def _roll(length: float, radius: float, squash: float = 1.0) -> trimesh.Trimesh:
    """A rolled napkin or towel lying along x on a flat of its polygonal section."""
    e = min(0.006, 0.3 * radius)
    roll = shapes.revolved_rod([(0.0, 0.0), (radius - e, 0.0), (radius, e), (radius, length - e), (radius - e, length),
                                (0.0, length)], _ROLL_SECTIONS)
    if squash != 1.0:
        roll.apply_scale((1.0, 1.0, squash))
    return roll


def _folded(p: Mapping[str, Any], ctx: BuildContext, color: tuple[float, ...]) -> list[ObjectPart]:
    """A folded cloth slab: bevelled, soft-cornered, with an optional hem band and stripes."""
    w, d, t = ctx.size(p["size"][0]), ctx.size(p["size"][1]), ctx.size(p["size"][2])
    if p.get("shape") == "triangle":
        def outline(a: float, b: float) -> np.ndarray:
            return np.array([(-a / 2.0, -b / 2.0), (a / 2.0, -b / 2.0), (0.0, b / 2.0)])
    else:
        def outline(a: float, b: float) -> np.ndarray:
            return shapes.rounded_rectangle(a, b, p.get("corner", 0.012), per_corner=4)
    parts = [ObjectPart("cloth", shapes.beveled_slab(outline, w, d, t, 0.35 * t), color)]
    if p.get("hem"):
        hem = shapes.outline_band(outline, w - 2.0 * 0.35 * t - 0.006, d - 2.0 * 0.35 * t - 0.006, 0.004,
                                  t - 0.0004, t + 0.0002)
        parts.append(ObjectPart("hem", hem, pick_color(ctx.rng, "stripe"), collision=False))
    n_stripes = p.get("stripes", 0)
    if n_stripes:
        xs = w / 2.0 - 0.025 - np.arange(n_stripes) * 0.014
        lo = np.column_stack([xs - 0.004, np.full(n_stripes, -d / 2.0 - 0.0003), np.full(n_stripes, 0.3 * t)])
        hi = np.column_stack([xs + 0.004, np.full(n_stripes, d / 2.0 + 0.0003), np.full(n_stripes, t + 0.0003)])
        parts.append(ObjectPart("stripes", shapes.boxes(lo, hi), pick_color(ctx.rng, "stripe"), collision=False))
    return parts


def build_napkin(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    color = pick_color(ctx.rng, p["palette"])
    if p.get("kind") != "rolled":
        return _folded(p, ctx, color)
    length, r = ctx.size(p["length"]), p["radius"]
    parts = [ObjectPart("cloth", _roll(length, r), color)]
    if p.get("ring"):
        # a napkin ring with the roll's flats, so the pair rests on the ring's flat face
        ring = shapes.revolved_rod([(r - 0.001, length / 2.0 - 0.012), (r + 0.004, length / 2.0 - 0.012),
                                    (r + 0.004, length / 2.0 + 0.012), (r - 0.001, length / 2.0 + 0.012),
                                    (r - 0.001, length / 2.0 - 0.012)], _ROLL_SECTIONS)
        parts.append(ObjectPart("ring", ring, pick_color(ctx.rng, p["ring"])))
    return parts


NAPKIN = CategoryDef(
    name="napkin",
    description="Napkin: folded cloth square, paper stack, triangle fold, or rolled (with a napkin ring).",
    variants=(
        dict(name="cloth_quarter_folded", size=(0.210, 0.210, 0.008), hem=True, palette="cloth", mass=0.045),
        dict(name="paper_stack", size=(0.165, 0.165, 0.018), corner=0.004, palette="white", mass=0.090,
             friction=0.6),
        dict(name="rectangle_fold", size=(0.220, 0.110, 0.010), hem=True, palette="cloth", mass=0.040),
        dict(name="triangle_fold", size=(0.300, 0.150, 0.006), shape="triangle", palette="cloth", mass=0.040),
        dict(name="rolled", kind="rolled", length=0.210, radius=0.018, palette="cloth", mass=0.045),
        dict(name="rolled_with_ring", kind="rolled", length=0.210, radius=0.018, ring="wood", palette="cloth",
             mass=0.070),
    ),
    build=build_napkin,
    extent_min=(0.155, 0.034, 0.005),
    extent_max=(0.315, 0.225, 0.050),
    mass_range=(0.010, 0.150),
    friction=0.8,
)


def build_towel(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    color = pick_color(ctx.rng, p["palette"])
    if p.get("kind") == "rolled":
        roll = _roll(ctx.size(p["length"]), ctx.size(p["radius"]), squash=0.8)
        return [ObjectPart("cloth", roll, color)]
    return _folded(p, ctx, color)


TOWEL = CategoryDef(
    name="towel",
    description="Towel folded flat (hand, bath, dish, washcloth, microfibre) or rolled, with stripes and folds.",
    variants=(
        dict(name="hand_towel_folded", size=(0.250, 0.150, 0.025), stripes=2, palette="cloth", mass=0.12),
        dict(name="bath_towel_folded", size=(0.350, 0.250, 0.060), stripes=2, palette="cloth", mass=0.50),
        dict(name="dish_towel_folded", size=(0.220, 0.140, 0.012), stripes=3, palette="cloth", mass=0.07),
        dict(name="washcloth", size=(0.150, 0.150, 0.010), palette="cloth", mass=0.05),
        dict(name="rolled_spa", kind="rolled", length=0.280, radius=0.045, palette="cloth", mass=0.30),
        dict(name="microfiber_cloth", size=(0.200, 0.150, 0.008), corner=0.006, palette="sponge", mass=0.04),
    ),
    build=build_towel,
    extent_min=(0.140, 0.080, 0.007),
    extent_max=(0.370, 0.265, 0.080),
    mass_range=(0.02, 0.65),
    friction=0.8,
)


def build_cushion(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    color = pick_color(ctx.rng, p["palette"])
    if p.get("kind") == "bolster":
        length, r = ctx.size(p["length"]), ctx.size(p["radius"])
        prof = [(0.0, 0.0)] + [(r * np.sin(a), 0.35 * r * (1.0 - np.cos(a))) for a in np.linspace(0.3, 0.5 * np.pi, 4)]
        prof += [(r * np.sin(a), length - 0.35 * r * (1.0 - np.cos(a))) for a in np.linspace(0.5 * np.pi, 0.3, 4)]
        body = shapes.revolved_rod(prof + [(0.0, length)], 16)
        body.apply_scale((1.0, 1.0, 0.9))  # squashed a little by its own weight
        return [ObjectPart("cushion", body, color)]
    size = tuple(ctx.size(v) for v in p["size"])
    body = shapes.superellipsoid(size, p.get("e_vertical", 1.3), p.get("e_horizontal", 0.3), n_lat=10, n_lon=28,
                                 flat_bottom=p.get("flat_bottom", 0.4), flat_top=0.1)
    parts = [ObjectPart("cushion", body, color)]
    if p.get("buttons"):
        k = np.linspace(-0.25, 0.25, 2)
        xy = [(0.0, 0.0)] + [(a * size[0], b * size[1]) for a in k for b in k]
        xs, ys = np.array(xy).T
        zs = shapes.top_height(body, xs, ys)
        buttons = shapes.combine([shapes.cylinder(0.009, z - 0.004, z + 0.002, (x, y), sections=12)
                                  for x, y, z in zip(xs, ys, zs)])
        parts.append(ObjectPart("buttons", buttons, pick_color(ctx.rng, p["palette"]), collision=False))
    return parts


CUSHION = CategoryDef(
    name="cushion",
    description="Cushion lying flat: pinched stuffed shape (square, lumbar, round, seat pad, tufted) or a bolster.",
    variants=(
        dict(name="square_40", size=(0.400, 0.400, 0.130), palette="cloth", mass=0.40),
        dict(name="lumbar_rect", size=(0.500, 0.300, 0.120), palette="fabric", mass=0.35),
        dict(name="round", size=(0.400, 0.400, 0.100), e_horizontal=1.0, palette="cloth", mass=0.35),
        dict(name="seat_pad", size=(0.400, 0.400, 0.050), e_vertical=0.4, e_horizontal=0.25, flat_bottom=0.6,
             palette="fabric", mass=0.30),
        dict(name="bolster", kind="bolster", length=0.450, radius=0.090, palette="cloth", mass=0.60),
        dict(name="tufted_square", size=(0.450, 0.450, 0.150), buttons=True, palette="fabric", mass=0.60),
    ),
    build=build_cushion,
    extent_min=(0.375, 0.160, 0.045),
    extent_max=(0.530, 0.480, 0.170),
    mass_range=(0.15, 0.90),
    friction=0.8,
)

CATEGORY_DEFS = (NAPKIN, TOWEL, CUSHION)
