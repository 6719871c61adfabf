"""Generators for stove and prep ware: pan, pot, kettle, cutting board.

Pans, pots and kettles are revolved about z with handles as separate parts; the robot takes a
pan by its long handle, a pot by a side handle or its rim, a kettle by its handle. Masses are
of the empty object (a kettle without water).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color, pick_color_or
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def _long_handle(x0: float, z0: float, length: float, tilt_deg: float, w0: float, t0: float, w1: float,
                 t1: float) -> trimesh.Trimesh:
    """A pan's handle from inside the wall at (x0, z0) out along +x, tilted up by ``tilt_deg``,
    from ``w0`` x ``t0`` at the pan to a ``w1`` x ``t1`` grip."""
    keys = [(0.0, w0, t0), (0.25 * length, 1.05 * w0, t0), (0.55 * length, w1, t1), (0.94 * length, w1, t1),
            (length, 0.75 * w1, 0.8 * t1)]
    s, w, t = shapes.keyframe_stations(keys, 10)
    tilt = np.deg2rad(tilt_deg)
    return shapes.flat_strip(x0 + s * np.cos(tilt), 0.0, w, z0 + s * np.sin(tilt), t, 0.45)


def _lid(r: float, z_rim: float, dome: float, knob: tuple[float, float]) -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """A domed lid resting on a rim of radius ``r`` at ``z_rim`` (a flange drops inside), and its knob."""
    lip = r + 0.003
    prof = [(0.0, z_rim - 0.006), (r - 0.004, z_rim - 0.006), (r - 0.004, z_rim), (lip, z_rim), (lip, z_rim + 0.003)]
    prof += [(lip * (1.0 - f), z_rim + 0.003 + dome * (2.0 * f - f * f)) for f in np.linspace(0.15, 1.0, 6)]
    lid = shapes.revolved(prof, 32)
    kr, kh = knob
    top = z_rim + 0.003 + dome
    knob_mesh = shapes.revolved([(0.0, top - 0.002), (0.5 * kr, top - 0.002), (0.6 * kr, top + 0.5 * kh),
                                 (kr, top + 0.8 * kh), (kr, top + kh), (0.0, top + kh)], 16)
    return lid, knob_mesh


def build_pan(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    rb, rt, h = ctx.size(p["r_bottom"]), ctx.size(p["r_top"]), ctx.size(p["height"])
    wall, bottom = p["wall"], p["bottom"]
    body_color = pick_color(ctx.rng, p["palette"])
    if p.get("square"):
        outline = lambda w, d: shapes.rounded_rectangle(w, d, 0.02, per_corner=5)  # noqa: E731
        body = shapes.open_container(outline, 2 * rb, 2 * rb, h, wall, bottom, top_scale=rt / rb)
        ridges = 7
        ys = (np.arange(ridges) - (ridges - 1) / 2.0) * (1.6 * rb / ridges)
        lo = np.column_stack([np.full(ridges, -0.8 * rb), ys - 0.003, np.full(ridges, bottom - 0.001)])
        hi = np.column_stack([np.full(ridges, 0.8 * rb), ys + 0.003, np.full(ridges, bottom + 0.004)])
        parts = [ObjectPart("body", body, body_color),
                 ObjectPart("ridges", shapes.boxes(lo, hi), body_color, collision=False)]
    else:
        body = shapes.vessel(shapes.flared_profile(rb, rt, h, p["corner"]), wall, bottom, int(p.get("sections", 40)))
        parts = [ObjectPart("body", body, body_color)]
    length, tilt, w0, t0, w1, t1 = p["handle"]
    handle = _long_handle(rt - 0.012, h - 0.004 - t0 / 2.0, ctx.size(length), tilt, w0, t0, w1, t1)
    handle_color = pick_color_or(ctx.rng, p.get("handle_palette"), body_color)
    parts.append(ObjectPart("handle", handle, handle_color))
    if p.get("helper"):  # a short lug opposite the handle, for a two-handed lift
        lug = shapes.rotated(_long_handle(rt - 0.01, h - 0.012, 0.045, 0.0, 0.04, 0.01, 0.03, 0.01), np.pi,
                             (0.0, 0.0, 1.0))
        parts.append(ObjectPart("helper", lug, handle_color))
    return parts


PAN = CategoryDef(
    name="pan",
    description="Frying pan, skillet, saute pan, crepe pan or wok: shallow revolved shell and a long handle.",
    variants=(
        # Induction bases are thick: that (and a slim handle) keeps the centre of mass over the base.
        dict(name="frying_24", r_bottom=0.090, r_top=0.120, height=0.045, corner=0.012, wall=0.003, bottom=0.007,
             handle=(0.19, 14.0, 0.018, 0.010, 0.026, 0.016), palette="nonstick", handle_palette="rubber", mass=0.90),
        dict(name="frying_28", r_bottom=0.105, r_top=0.140, height=0.050, corner=0.014, wall=0.003, bottom=0.007,
             handle=(0.20, 14.0, 0.020, 0.011, 0.028, 0.018), palette="nonstick", handle_palette="rubber", mass=1.20),
        dict(name="cast_iron_skillet", r_bottom=0.110, r_top=0.130, height=0.050, corner=0.015, wall=0.005,
             bottom=0.006, handle=(0.15, 8.0, 0.024, 0.012, 0.026, 0.014), helper=True, palette="dark_metal",
             mass=2.30),
        dict(name="saute_deep", r_bottom=0.115, r_top=0.122, height=0.065, corner=0.020, wall=0.003, bottom=0.005,
             handle=(0.20, 12.0, 0.020, 0.012, 0.028, 0.020), palette="metal", handle_palette="metal", mass=1.60),
        dict(name="crepe", r_bottom=0.110, r_top=0.122, height=0.018, corner=0.008, wall=0.003, bottom=0.004,
             handle=(0.19, 8.0, 0.020, 0.012, 0.028, 0.018), palette="nonstick", handle_palette="wood", mass=0.90),
        dict(name="grill_square", r_bottom=0.125, r_top=0.130, height=0.045, wall=0.005, bottom=0.006, square=True,
             handle=(0.17, 10.0, 0.022, 0.012, 0.028, 0.018), palette="dark_metal", handle_palette="rubber",
             mass=2.00),
    ),
    build=build_pan,
    extent_min=(0.38, 0.20, 0.035),
    extent_max=(0.50, 0.30, 0.110),
    mass_range=(0.60, 2.60),
    friction=0.55,
)


def build_pot(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    r, h = ctx.size(p["radius"]), ctx.size(p["height"])
    rt = r * p.get("flare", 1.02)
    body_color = pick_color(ctx.rng, p["palette"])
    body = shapes.vessel(shapes.flared_profile(r, rt, h, p["corner"]), p["wall"], p["bottom"], 40)
    parts = [ObjectPart("body", body, body_color)]
    handle_color = pick_color_or(ctx.rng, p.get("handle_palette"), body_color)
    if p["handles"] == "long":
        length, tilt, w0, t0, w1, t1 = p["long"]
        parts.append(ObjectPart("handle", _long_handle(rt - 0.01, h - 0.008 - t0 / 2.0, ctx.size(length), tilt,
                                                       w0, t0, w1, t1), handle_color))
    else:
        reach, thick, width = p["loops"]
        wall_mid = rt - p["wall"] / 2.0
        parts.append(ObjectPart("handles", shapes.side_loops(wall_mid, h - 0.055, h - 0.015, reach, thick, width),
                                handle_color))
    if p.get("lid"):
        dome, knob_r, knob_h = p["lid"]
        lid, knob = _lid(rt, h, dome, (knob_r, knob_h))
        parts.append(ObjectPart("lid", lid, pick_color(ctx.rng, p.get("lid_palette", p["palette"]),
                                                       alpha=p.get("lid_alpha", 1.0))))
        parts.append(ObjectPart("knob", knob, handle_color))
    return parts


POT = CategoryDef(
    name="pot",
    description="Cooking pot: revolved straight-walled shell, side loop handles or a long handle, optional lid.",
    variants=(
        dict(name="stock_pot", radius=0.110, height=0.170, corner=0.012, wall=0.0025, bottom=0.005, handles="loops",
             loops=(0.028, 0.005, 0.012), lid=(0.018, 0.018, 0.022), palette="metal", mass=2.00),
        dict(name="saucepan", radius=0.080, height=0.090, corner=0.010, wall=0.0025, bottom=0.005, handles="long",
             long=(0.18, 10.0, 0.020, 0.012, 0.028, 0.020), lid=(0.012, 0.015, 0.020), palette="metal",
             handle_palette="rubber", lid_palette="glass", lid_alpha=0.5, mass=1.00),
        dict(name="dutch_oven", radius=0.120, height=0.110, corner=0.020, wall=0.006, bottom=0.007, handles="loops",
             loops=(0.022, 0.007, 0.016), lid=(0.020, 0.020, 0.018), palette="enamel", handle_palette="dark_metal",
             mass=4.20),
        dict(name="milk_pan", radius=0.065, height=0.075, corner=0.006, wall=0.002, bottom=0.006, handles="long",
             long=(0.15, 12.0, 0.016, 0.009, 0.022, 0.014), palette="enamel", handle_palette="wood", mass=0.55),
        dict(name="casserole", radius=0.120, height=0.085, corner=0.012, wall=0.003, bottom=0.005, handles="loops",
             loops=(0.024, 0.005, 0.014), lid=(0.015, 0.018, 0.020), palette="metal", lid_palette="glass",
             lid_alpha=0.5, mass=1.60),
        dict(name="copper_saucepan", radius=0.085, height=0.095, corner=0.008, wall=0.0025, bottom=0.004,
             handles="long", long=(0.19, 14.0, 0.018, 0.012, 0.024, 0.016), lid=(0.014, 0.014, 0.018),
             palette="copper", handle_palette="metal", mass=1.40),
    ),
    build=build_pot,
    extent_min=(0.170, 0.110, 0.075),
    extent_max=(0.370, 0.265, 0.235),
    mass_range=(0.40, 4.80),
    friction=0.55,
)


def _kettle_body(rb: float, r_max: float, z_max: float, r_top: float, h: float, z0: float) -> trimesh.Trimesh:
    """A closed kettle body from ``z0``: out to ``r_max`` at ``z_max``, in to ``r_top`` at ``h``."""
    c = min(0.012, 0.5 * rb)
    prof = [(0.0, z0), (rb - c, z0), (rb, z0 + c)]
    prof += [(rb + (r_max - rb) * np.sin(0.5 * np.pi * f), z0 + c + (z_max - z0 - c) * f) for f in (0.5, 1.0)]
    prof += [(r_max + (r_top - r_max) * f * f, z_max + (h - z_max) * f) for f in np.linspace(0.25, 1.0, 4)]
    prof += [(0.0, h)]
    return shapes.revolved(prof, 32)


def _r_at(z: float, rb: float, r_max: float, r_top: float, z0: float, z_max: float, h: float) -> float:
    """The kettle body's radius at height ``z`` (for rooting handles and spouts in the wall)."""
    if z <= z_max:
        return rb + (r_max - rb) * float(np.clip((z - z0) / (z_max - z0), 0.0, 1.0))
    f = (z - z_max) / (h - z_max)
    return r_max + (r_top - r_max) * f * f


def build_kettle(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    rb, r_max, r_top = (ctx.size(v) for v in p["radii"])
    h = ctx.size(p["height"])
    z_max = p["belly_at"] * h
    z0 = p.get("base", (0.0, 0.0))[1]
    body_color = pick_color(ctx.rng, p["palette"], alpha=p.get("alpha", 1.0))
    trim_palette = p.get("trim_palette", "electronics")
    trim = pick_color(ctx.rng, trim_palette)
    parts = [ObjectPart("body", _kettle_body(rb, r_max, z_max, r_top, h, z0), body_color)]
    if z0 > 0:
        base_r = p["base"][0]
        parts.append(ObjectPart("base", shapes.revolved([(0.0, 0.0), (base_r - 0.004, 0.0), (base_r, 0.004),
                                                         (base_r, z0 + 0.002), (0.0, z0 + 0.002)], 32), trim))

    def r(z: float) -> float:
        return _r_at(z, rb, r_max, r_top, z0, z_max, h)

    style = p["handle"]
    if style == "bail":  # an arch over the lid, rooted in the shoulder on both sides
        zr = h - 0.25 * (h - z_max)
        xr = r(zr) - 0.008
        a = np.linspace(0.0, np.pi, 20)
        path = np.column_stack([-xr * np.cos(a), np.zeros_like(a), zr + p["bail_h"] * np.sin(a)])
        handle = shapes.tube(path, 0.009, 0.011, sections=10, binormal_hint=(0.0, 1.0, 0.0))
    else:
        z_low, z_high = z0 + 0.25 * (h - z0), h - 0.015
        handle = shapes.loop_handle(r(z_low) - 0.006, r(z_high) - 0.006, z_low, z_high, p["reach"], 0.010, 0.013,
                                    samples=20, sections=10)
    parts.append(ObjectPart("handle", handle, trim))
    spout_kind = p["spout"]
    if spout_kind == "lip":
        parts.append(ObjectPart("spout", shapes.spout(r(h - 0.02) - 0.004, h - 0.012, 0.04, 0.022, 0.03), body_color))
    else:
        if spout_kind == "gooseneck":
            c = np.array([[-r(0.03) + 0.01, 0.03], [-r_max - 0.03, 0.02], [-r_max - 0.03, h + 0.02],
                          [-r_max - 0.10, h + 0.01]])
            radii = np.linspace(0.006, 0.0045, 24)
        else:  # a short stovetop spout rising from the belly
            c = np.array([[-r(0.3 * h) + 0.012, 0.3 * h], [-r_max - 0.02, 0.45 * h], [-r_max - 0.04, 0.62 * h],
                          [-r_max - 0.065, 0.75 * h]])
            radii = np.linspace(0.013, 0.007, 24)
        s = np.linspace(0.0, 1.0, 24)[:, None]
        bez = (1 - s) ** 3 * c[0] + 3 * (1 - s) ** 2 * s * c[1] + 3 * (1 - s) * s ** 2 * c[2] + s ** 3 * c[3]
        path = np.column_stack([bez[:, 0], np.zeros(len(bez)), bez[:, 1]])
        parts.append(ObjectPart("spout", shapes.tube(path, radii, sections=10), body_color))
    lid_r = max(r_top - 0.004, 0.02)
    lid = shapes.revolved([(0.0, h - 0.004), (lid_r, h - 0.004), (lid_r, h + 0.004), (0.5 * lid_r, h + 0.009),
                           (0.0, h + 0.010)], 32)
    parts.append(ObjectPart("lid", lid, trim))
    return parts


KETTLE = CategoryDef(
    name="kettle",
    description="Kettle: closed revolved body, loop or bail handle, lip or tube spout, lid; electric ones on a base.",
    variants=(
        dict(name="electric_jug", radii=(0.075, 0.078, 0.060), height=0.235, belly_at=0.25, base=(0.085, 0.022),
             handle="loop", reach=0.050, spout="lip", palette="plastic", mass=1.20),
        dict(name="electric_steel", radii=(0.080, 0.085, 0.055), height=0.215, belly_at=0.30, base=(0.088, 0.020),
             handle="loop", reach=0.045, spout="lip", palette="metal", mass=1.35),
        dict(name="stovetop_whistling", radii=(0.085, 0.105, 0.045), height=0.185, belly_at=0.35, handle="bail",
             bail_h=0.085, spout="tube", palette="enamel", trim_palette="dark_metal", mass=1.10),
        dict(name="gooseneck_pour_over", radii=(0.070, 0.072, 0.050), height=0.140, belly_at=0.30, handle="loop",
             reach=0.045, spout="gooseneck", palette="dark_metal", trim_palette="wood", mass=0.85),
        dict(name="glass_electric", radii=(0.078, 0.080, 0.065), height=0.225, belly_at=0.30, base=(0.090, 0.025),
             handle="loop", reach=0.045, spout="lip", palette="glass", alpha=0.45, mass=1.30),
        dict(name="travel_mini", radii=(0.055, 0.057, 0.046), height=0.150, belly_at=0.30, base=(0.062, 0.018),
             handle="loop", reach=0.035, spout="lip", palette="plastic", mass=0.60),
    ),
    build=build_kettle,
    extent_min=(0.140, 0.110, 0.140),
    extent_max=(0.320, 0.230, 0.300),
    mass_range=(0.45, 1.60),
    friction=0.55,
)


def build_cutting_board(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    w, d, t = ctx.size(p["size"][0]), ctx.size(p["size"][1]), p["size"][2]
    color = pick_color(ctx.rng, p["palette"])
    if p.get("round"):
        outline = lambda a, b: shapes.ellipse(a / 2.0, b / 2.0, 40)  # noqa: E731
    else:
        outline = lambda a, b: shapes.rounded_rectangle(a, b, p.get("corner", 0.015), per_corner=5)  # noqa: E731
    parts = [ObjectPart("board", shapes.beveled_slab(outline, w, d, t, 0.002), color)]
    if p.get("tab"):  # a handle tab at +x with a hanging hole
        tab_l, tab_w = p["tab"]
        stadium = lambda a, b: shapes.rounded_rectangle(a, b, 0.5 * tab_w, per_corner=6)  # noqa: E731
        tab = shapes.translated(shapes.beveled_slab(stadium, tab_l + 0.03, tab_w, t, 0.002),
                                (w / 2.0 + tab_l / 2.0 - 0.015, 0.0, 0.0))
        parts.append(ObjectPart("tab", tab, color))
        hole = shapes.cylinder(0.009, 0.0002, t + 0.0003, (w / 2.0 + tab_l - 0.5 * tab_w, 0.0), sections=16)
        parts.append(ObjectPart("hole", hole, pick_color(ctx.rng, "dark_metal"), collision=False))
    if p.get("groove"):
        groove = shapes.outline_band(outline, w - 0.04, d - 0.04, 0.006, t - 0.0004, t + 0.0003)
        parts.append(ObjectPart("groove", groove, pick_color(ctx.rng, "wood"), collision=False))
    return parts


CUTTING_BOARD = CategoryDef(
    name="cutting_board",
    description="Cutting board lying flat: bevelled slab (rectangular, round or with a handle tab).",
    variants=(
        dict(name="wooden_rect", size=(0.360, 0.240, 0.020), palette="wood", mass=1.10, friction=0.6),
        dict(name="plastic_rect", size=(0.300, 0.200, 0.010), palette="plastic", corner=0.01, mass=0.40),
        dict(name="paddle_handle", size=(0.300, 0.200, 0.018), tab=(0.100, 0.050), palette="wood", mass=0.85,
             friction=0.6),
        dict(name="round_serving", size=(0.300, 0.300, 0.020), round=True, palette="wood", mass=0.95, friction=0.6),
        dict(name="end_grain_block", size=(0.400, 0.280, 0.040), corner=0.006, palette="wood", mass=2.40,
             friction=0.6),
        dict(name="bamboo_grooved", size=(0.330, 0.230, 0.018), groove=True, palette="wood", mass=0.90, friction=0.6),
    ),
    build=build_cutting_board,
    extent_min=(0.280, 0.185, 0.008),
    extent_max=(0.430, 0.320, 0.042),
    mass_range=(0.25, 2.80),
    friction=0.5,
)

CATEGORY_DEFS = (PAN, POT, KETTLE, CUTTING_BOARD)
