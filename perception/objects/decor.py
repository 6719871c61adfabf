"""Generators for decor and storage around the home: basket, vase, candle.

Baskets are open containers with woven bands and a wrapped rim (the rim is where the robot
takes them); vases are revolved vessels from a few (radius, height) keys; candles are wax
bodies with a wick, alone or in a holder, jar or tin.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def build_basket(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    w, d, h = (ctx.size(v) for v in p["size"])
    wall, flare = p["wall"], p.get("flare", 1.1)
    if p.get("shape") == "round":
        outline = lambda a, b: shapes.ellipse(a / 2.0, b / 2.0, 32)  # noqa: E731
    else:
        outline = lambda a, b: shapes.rounded_rectangle(a, b, p.get("corner", 0.03), per_corner=5)  # noqa: E731
    color = pick_color(ctx.rng, p["palette"])
    band_color = pick_color(ctx.rng, p.get("band_palette", p["palette"]))
    parts = [ObjectPart("body", shapes.open_container(outline, w, d, h, wall, p.get("bottom", wall), flare), color)]
    bands = []
    for z in np.linspace(0.2, 0.75, p["bands"]) * h:  # woven bands standing proud of the wall
        s = 1.0 + (flare - 1.0) * z / h
        bands.append(shapes.outline_band(outline, w * s + 0.003, d * s + 0.003, 0.6 * wall + 0.0015, z - 0.004,
                                         z + 0.004))
    parts.append(ObjectPart("weave", shapes.combine(bands), band_color, collision=False))
    rim = shapes.outline_band(outline, w * flare + 0.006, d * flare + 0.006, wall + 0.006, h - 0.012, h + 0.004)
    parts.append(ObjectPart("rim", rim, band_color))
    if p.get("arch"):  # a bail handle over the top, across the short side
        a = np.linspace(0.0, np.pi, 18)
        half = 0.5 * d * flare - 0.5 * wall
        path = np.column_stack([np.zeros(len(a)), -half * np.cos(a), h - 0.02 + (p["arch"] + 0.02) * np.sin(a)])
        handle = shapes.tube(path, 0.006, 0.012, sections=8, binormal_hint=(1.0, 0.0, 0.0))
        parts.append(ObjectPart("handle", handle, band_color))
    if p.get("side_handles"):
        loops = shapes.side_loops(0.5 * w * flare - 0.5 * wall, h - 0.05, h - 0.012, 0.03, 0.006, 0.012)
        parts.append(ObjectPart("handles", loops, band_color))
    return parts


BASKET = CategoryDef(
    name="basket",
    description="Woven basket: open container (oval, rectangular, round) with weave bands, wrapped rim, handles.",
    variants=(
        dict(name="bread_oval", size=(0.280, 0.200, 0.080), shape="round", wall=0.006, flare=1.12, bands=2,
             palette="wicker", mass=0.20),
        dict(name="storage_rect", size=(0.300, 0.220, 0.160), wall=0.008, flare=1.05, bands=4, palette="wicker",
             band_palette="wood", mass=0.45),
        dict(name="round_fruit", size=(0.260, 0.260, 0.100), shape="round", wall=0.007, flare=1.15, bands=3,
             palette="wicker", mass=0.30),
        dict(name="wire_metal", size=(0.260, 0.180, 0.120), wall=0.003, flare=1.04, bands=3, corner=0.015,
             palette="dark_metal", mass=0.35, friction=0.5),
        dict(name="shopping_arch_handle", size=(0.320, 0.220, 0.150), wall=0.006, flare=1.06, bands=3, arch=0.12,
             palette="wicker", band_palette="wood", mass=0.50),
        dict(name="round_side_handles", size=(0.300, 0.300, 0.120), shape="round", wall=0.007, flare=1.08, bands=3,
             side_handles=True, palette="wicker", mass=0.40),
    ),
    build=build_basket,
    extent_min=(0.260, 0.180, 0.080),
    extent_max=(0.420, 0.360, 0.300),
    mass_range=(0.10, 0.80),
    friction=0.7,
)


def _keyed_profile(keys: np.ndarray, h: float, radial: float, n: int = 14) -> list[tuple[float, float]]:
    """Outer (radius, z) profile through (radius, height fraction) keys, eased between keys,
    with a small chamfer at the foot."""
    zs = np.linspace(0.0, 1.0, n)
    i = np.clip(np.searchsorted(keys[:, 1], zs, side="right") - 1, 0, len(keys) - 2)
    t = (zs - keys[i, 1]) / (keys[i + 1, 1] - keys[i, 1])
    rs = (keys[i, 0] + (keys[i + 1, 0] - keys[i, 0]) * shapes.smooth_step(t)) * radial
    c = min(0.004, 0.3 * rs[0])
    return [(rs[0] - c, 0.0), (rs[0], c)] + [(r, z * h) for r, z in zip(rs[1:], zs[1:])]


def build_vase(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    h = ctx.size(p["height"])
    sections = int(p.get("sections", 32))
    prof = _keyed_profile(np.asarray(p["profile"], dtype=float), h, ctx.size(1.0))
    body = shapes.vessel(prof, p["wall"], p["bottom"], sections)
    if sections < 12:
        body = shapes.rotated(body, np.pi / sections, (0.0, 0.0, 1.0))
    return [ObjectPart("body", body, pick_color(ctx.rng, p["palette"], alpha=p.get("alpha", 1.0)))]


VASE = CategoryDef(
    name="vase",
    description="Flower vase: revolved open vessel (cylinder, bulb with neck, bud, trumpet, square, amphora).",
    variants=(
        dict(name="cylinder_glass", height=0.250, profile=((0.045, 0.0), (0.045, 1.0)), wall=0.004, bottom=0.012,
             palette="glass", alpha=0.4, mass=0.90, friction=0.45),
        dict(name="bulb_neck", height=0.250, profile=((0.040, 0.0), (0.075, 0.35), (0.025, 0.80), (0.032, 1.0)),
             wall=0.005, bottom=0.008, palette="ceramic", mass=0.80),
        dict(name="bud_small", height=0.150, profile=((0.025, 0.0), (0.030, 0.30), (0.012, 0.80), (0.016, 1.0)),
             wall=0.003, bottom=0.006, palette="ceramic", mass=0.20),
        dict(name="trumpet_flared", height=0.280, profile=((0.040, 0.0), (0.030, 0.30), (0.070, 1.0)), wall=0.004,
             bottom=0.010, palette="glass", alpha=0.45, mass=0.70, friction=0.45),
        dict(name="square_ceramic", height=0.200, sections=4, profile=((0.060, 0.0), (0.062, 1.0)), wall=0.006,
             bottom=0.008, palette="ceramic", mass=0.90),
        dict(name="amphora_terracotta", height=0.320, profile=((0.045, 0.0), (0.090, 0.45), (0.040, 0.85),
                                                               (0.050, 1.0)),
             wall=0.007, bottom=0.010, palette="terracotta", mass=1.40, friction=0.65),
    ),
    build=build_vase,
    extent_min=(0.045, 0.045, 0.140),
    extent_max=(0.190, 0.190, 0.335),
    mass_range=(0.10, 1.80),
    friction=0.55,
)


def _wax(r: float, h: float, z0: float = 0.0, sections: int = 32, taper: float = 1.0) -> trimesh.Trimesh:
    """A candle's wax body from ``z0``: slightly rounded shoulder, shallow dip round the wick."""
    rt = r * taper
    m = shapes.revolved([(0.0, z0), (r - 0.0015, z0), (r, z0 + 0.0015), (rt, z0 + h - 0.003), (rt - 0.002, z0 + h),
                         (0.6 * rt, z0 + h - 0.003), (0.0, z0 + h - 0.004)], sections)
    return shapes.rotated(m, np.pi / sections, (0.0, 0.0, 1.0)) if sections < 12 else m


def _wick(z_top: float) -> trimesh.Trimesh:
    return shapes.cylinder(0.0012, z_top - 0.008, z_top + 0.008, sections=8)


def build_candle(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    r, h = ctx.size(p["radius"]), ctx.size(p["height"])
    kind = p.get("kind", "pillar")
    wax_color = pick_color(ctx.rng, "wax")
    wick_color = pick_color(ctx.rng, "wick")
    if kind == "pillar":
        wax = _wax(r, h, sections=int(p.get("sections", 32)))
        return [ObjectPart("wax", wax, wax_color), ObjectPart("wick", _wick(h - 0.004), wick_color, collision=False)]
    if kind == "taper":
        base_r, socket_z = p["holder"]
        holder = shapes.revolved([(0.0, 0.0), (base_r, 0.0), (base_r, 0.004), (0.5 * base_r, 0.010),
                                  (0.012, 0.016), (0.010, socket_z - 0.012), (r + 0.004, socket_z - 0.004),
                                  (r + 0.004, socket_z), (0.0, socket_z)], 32)
        wax = _wax(r, h, z0=socket_z - 0.012, sections=24, taper=0.85)
        return [ObjectPart("holder", holder, pick_color(ctx.rng, p.get("holder_palette", "gold"))),
                ObjectPart("wax", wax, wax_color),
                ObjectPart("wick", _wick(socket_z - 0.012 + h - 0.004), wick_color, collision=False)]
    # a container candle: cup (metal or glass), the wax inside it, optional lid
    wall = p["wall"]
    cup = shapes.cup_shell(r, r * p.get("flare", 1.0), h, wall, p.get("bottom", wall), sections=32, chamfer=0.001)
    cup_palette = p["cup_palette"]
    fill = p.get("fill", 0.8)
    wax = shapes.cylinder(r - wall - 0.0003, p.get("bottom", wall) - 0.0002, fill * h, sections=32)
    parts = [ObjectPart("cup", cup, pick_color(ctx.rng, cup_palette, alpha=p.get("alpha", 1.0))),
             ObjectPart("wax", wax, wax_color, collision=False),
             ObjectPart("wick", _wick(fill * h + 0.002), wick_color, collision=False)]
    if p.get("lid"):
        rt = r * p.get("flare", 1.0)
        lid = shapes.revolved([(0.0, h - 0.008), (rt + 0.0012, h - 0.008), (rt + 0.0012, h + 0.003), (0.0, h + 0.003)],
                              32)
        parts.append(ObjectPart("lid", lid, pick_color(ctx.rng, p["lid"])))
    return parts


CANDLE = CategoryDef(
    name="candle",
    description="Candle with a wick: pillar, taper in a holder, tealight, jar candle, votive, tin with lid.",
    variants=(
        dict(name="pillar", radius=0.035, height=0.100, mass=0.30),
        dict(name="taper_in_holder", radius=0.011, height=0.240, kind="taper", holder=(0.045, 0.045), mass=0.35),
        dict(name="tealight", radius=0.019, height=0.016, kind="cup", wall=0.0004, cup_palette="metal", fill=0.85,
             mass=0.012),
        dict(name="jar_candle", radius=0.040, height=0.090, kind="cup", wall=0.003, bottom=0.008, fill=0.7,
             cup_palette="glass", alpha=0.45, mass=0.45),
        dict(name="votive", radius=0.025, height=0.050, sections=32, mass=0.06),
        dict(name="tin_with_lid", radius=0.038, height=0.045, kind="cup", wall=0.0006, fill=0.75, lid="metal",
             cup_palette="metal", mass=0.15),
    ),
    build=build_candle,
    extent_min=(0.036, 0.036, 0.015),
    extent_max=(0.095, 0.095, 0.300),
    mass_range=(0.008, 0.60),
    friction=0.6,
)

CATEGORY_DEFS = (BASKET, VASE, CANDLE)
