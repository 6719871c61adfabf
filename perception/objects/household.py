"""Generators for other desk and household objects: laptop, lamp, box, sponge."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def build_laptop(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Base at the front (-y), lid hinged at the base's top back edge and opened by ``open_deg``."""
    w, d = ctx.size(p["width"]), ctx.size(p["depth"])
    tb, tl = p["base_thick"], p["lid_thick"]
    hw, hd = w / 2.0, d / 2.0
    lid_d = d - 0.002
    shell = pick_color(ctx.rng, "laptop_shell")
    base = shapes.rounded_box((w, d, tb), min(0.004, 0.4 * tb), (0.0, 0.0, tb / 2.0))
    lid = shapes.rounded_box((w, lid_d, tl), min(0.004, 0.4 * tl), (0.0, hd - lid_d / 2.0, tb + tl / 2.0))
    bezel = 0.008
    screen = shapes.box_between((-hw + bezel, hd - lid_d + 0.012, tb - 0.0004), (hw - bezel, hd - bezel, tb + 0.0005))
    keyboard = shapes.box_between((-hw + 0.018, -hd + 0.45 * d, tb - 0.0005), (hw - 0.018, hd - 0.014, tb + 0.0003))
    pad_w, pad_d = 0.33 * w, 0.30 * d
    trackpad = shapes.box_between((-pad_w / 2.0, -hd + 0.015, tb - 0.0005), (pad_w / 2.0, -hd + 0.015 + pad_d,
                                                                            tb + 0.0002))
    opening = -np.deg2rad(ctx.size(p["open_deg"]))
    hinge = (0.0, hd, tb)
    lid = shapes.rotated(lid, opening, (1.0, 0.0, 0.0), hinge)
    screen = shapes.rotated(screen, opening, (1.0, 0.0, 0.0), hinge)
    return [
        ObjectPart("base", base, shell),
        ObjectPart("lid", lid, shell),
        ObjectPart("screen", screen, pick_color(ctx.rng, "screen"), collision=False),
        ObjectPart("keyboard", keyboard, pick_color(ctx.rng, "keys"), collision=False),
        ObjectPart("trackpad", trackpad, pick_color(ctx.rng, "laptop_shell"), collision=False),
    ]


LAPTOP = CategoryDef(
    name="laptop",
    description="Open laptop: base slab and a lid (separate part) hinged open, screen and keyboard inlays.",
    variants=(
        dict(name="ultrabook_13", width=0.304, depth=0.212, base_thick=0.011, lid_thick=0.005, open_deg=110,
             mass=1.25),
        dict(name="notebook_14", width=0.323, depth=0.224, base_thick=0.014, lid_thick=0.006, open_deg=115,
             mass=1.45),
        dict(name="notebook_15", width=0.360, depth=0.245, base_thick=0.018, lid_thick=0.007, open_deg=105,
             mass=1.90),
        dict(name="gaming_16", width=0.360, depth=0.270, base_thick=0.024, lid_thick=0.008, open_deg=120,
             mass=2.40),
        dict(name="chromebook_11", width=0.290, depth=0.200, base_thick=0.018, lid_thick=0.007, open_deg=100,
             mass=1.10),
        dict(name="wide_open_13", width=0.300, depth=0.210, base_thick=0.013, lid_thick=0.005, open_deg=135,
             mass=1.30),
    ),
    build=build_laptop,
    extent_min=(0.270, 0.200, 0.140),
    extent_max=(0.380, 0.450, 0.290),
    mass_range=(0.90, 2.60),
    friction=0.6,
)


def _cone_shade(r_closed: float, r_open: float, height: float, wall: float) -> trimesh.Trimesh:
    """A lamp shade closed at its narrow end (at the origin) and opening along +z."""
    return shapes.cup_shell(r_closed, r_open, height, wall, wall, sections=48)


def _placed(mesh: trimesh.Trimesh, direction: tuple[float, float, float], at: np.ndarray) -> trimesh.Trimesh:
    out = mesh.copy()
    out.apply_transform(shapes.frame_from_z(direction))
    out.apply_translation(at)
    return out


def build_lamp(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    rb, hb = ctx.size(p["base_r"]), p["base_h"]
    base = shapes.revolved([(0.0, 0.0), (rb, 0.0), (rb, 0.6 * hb), (0.85 * rb, hb), (0.0, hb)], 48)
    body_color = pick_color(ctx.rng, "lamp_body")
    shade_color = pick_color(ctx.rng, p.get("shade_palette", "lamp_shade"))
    parts = [ObjectPart("base", base, body_color)]
    style = p["style"]
    stem_r = p["stem_r"]
    down = (0.0, 0.0, -1.0)
    if style in ("cone", "drum", "dome"):
        top = hb + ctx.size(p["stem_len"])
        parts.append(ObjectPart("stem", shapes.cylinder(stem_r, hb - 0.002, top, sections=24), body_color))
        if style == "cone":
            r_closed, r_open, hs = p["shade"]
            shade = _placed(_cone_shade(r_closed, r_open, hs, 0.0015), down, np.array([0.0, 0.0, top + 0.0015]))
            bulb_at = top - 0.45 * hs
        elif style == "drum":
            r, hs = p["shade"]
            shade = shapes.ring(r - 0.0015, r, top + 0.02 - hs, top + 0.02, 64)
            bulb_at = top - 0.02
        else:
            ro, t = p["shade"]
            theta = np.linspace(0.0, 0.5 * np.pi, 16)
            outer = [(ro * np.sin(a), ro * np.cos(a)) for a in theta]
            inner = [((ro - t) * np.sin(a), (ro - t) * np.cos(a)) for a in theta[::-1]]
            shade = shapes.translated(shapes.revolved(outer + inner, 64), (0.0, 0.0, top - (ro - t)))
            bulb_at = top - 0.5 * ro
        parts.append(ObjectPart("shade", shade, shade_color))
        bulb = shapes.translated(trimesh.creation.icosphere(2, 0.025), (0.0, 0.0, bulb_at))
    else:
        if style == "arm":
            l1, l2 = p["arms"]
            p0 = np.array([0.0, 0.0, hb - 0.002])
            p1 = p0 + l1 * np.array([-np.sin(np.deg2rad(15)), 0.0, np.cos(np.deg2rad(15))])
            p2 = p1 + l2 * np.array([np.cos(np.deg2rad(20)), 0.0, np.sin(np.deg2rad(20))])
            arm = shapes.combine([
                shapes.tube(np.array([p0, p1]), stem_r, sections=16),
                shapes.tube(np.array([p1, p2]), stem_r, sections=16),
                shapes.translated(trimesh.creation.icosphere(2, 1.6 * stem_r), p1),
            ])
            end, aim = p2, np.array([0.45, 0.0, -0.89])
        else:  # gooseneck: a quadratic Bezier from straight up to horizontal
            height, reach = p["neck"]
            c0, c1, c2 = np.array([0.0, 0.0, hb - 0.002]), np.array([0.0, 0.0, hb + height]), \
                np.array([reach, 0.0, hb + height])
            s = np.linspace(0.0, 1.0, 32)[:, None]
            path = (1 - s) ** 2 * c0 + 2 * (1 - s) * s * c1 + s ** 2 * c2
            arm = shapes.tube(path, stem_r, sections=16)
            end, aim = c2, np.array([0.30, 0.0, -0.95])
        aim = aim / np.linalg.norm(aim)
        parts.append(ObjectPart("arm", arm, body_color))
        r_closed, r_open, hs = p["shade"]
        shade = _placed(_cone_shade(r_closed, r_open, hs, 0.0015), tuple(aim), end - 0.004 * aim)
        parts.append(ObjectPart("shade", shade, shade_color))
        bulb = shapes.translated(trimesh.creation.icosphere(2, 0.02), end + 0.5 * hs * aim)
    parts.append(ObjectPart("bulb", shapes.solid(bulb), pick_color(ctx.rng, "bulb"), collision=False))
    return parts


LAMP = CategoryDef(
    name="lamp",
    description="Desk or table lamp: weighted base, stem or arm, shade and bulb as separate parts.",
    variants=(
        dict(name="desk_cone", style="cone", base_r=0.075, base_h=0.022, stem_r=0.007, stem_len=0.30,
             shade=(0.035, 0.090, 0.12), mass=1.2),
        dict(name="table_drum", style="drum", base_r=0.070, base_h=0.030, stem_r=0.007, stem_len=0.30,
             shade=(0.12, 0.16), mass=1.5),
        dict(name="architect_arm", style="arm", base_r=0.080, base_h=0.025, stem_r=0.006, arms=(0.22, 0.22),
             shade=(0.025, 0.070, 0.12), shade_palette="lamp_body", mass=1.4),
        dict(name="mushroom_dome", style="dome", base_r=0.065, base_h=0.020, stem_r=0.010, stem_len=0.20,
             shade=(0.11, 0.003), mass=0.9),
        dict(name="bedside_small", style="cone", base_r=0.055, base_h=0.020, stem_r=0.006, stem_len=0.18,
             shade=(0.050, 0.080, 0.10), mass=0.7),
        dict(name="gooseneck", style="gooseneck", base_r=0.070, base_h=0.025, stem_r=0.005, neck=(0.30, 0.13),
             shade=(0.020, 0.050, 0.09), shade_palette="lamp_body", mass=0.9),
    ),
    build=build_lamp,
    extent_min=(0.100, 0.100, 0.180),
    extent_max=(0.450, 0.300, 0.550),
    mass_range=(0.5, 2.5),
    friction=0.6,
)


def build_box(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    lx, ly, h = (ctx.size(v) for v in p["size"])
    hx, hy = lx / 2.0, ly / 2.0
    color = pick_color(ctx.rng, p["palette"])
    parts = [ObjectPart("body", shapes.box_between((-hx, -hy, 0.0), (hx, hy, h)), color)]
    e = 0.0004
    kind = p.get("kind")
    if kind == "tape":
        tape = shapes.box_between((-hx - e, -0.024, h - 0.05), (hx + e, 0.024, h + e))
        parts.append(ObjectPart("tape", tape, pick_color(ctx.rng, "tape"), collision=False))
    elif kind == "lid":
        lid = shapes.box_between((-hx - 0.003, -hy - 0.003, h - 0.03), (hx + 0.003, hy + 0.003, h + 0.003))
        parts.append(ObjectPart("lid", lid, pick_color(ctx.rng, p.get("lid_palette", p["palette"]))))
    elif kind == "ribbon":
        ribbon = pick_color(ctx.rng, "ribbon")
        bands = shapes.combine([
            shapes.box_between((-hx - e, -0.012, 0.0), (hx + e, 0.012, h + e)),
            shapes.box_between((-0.012, -hy - e, 0.0), (0.012, hy + e, h + e)),
        ])
        loop = shapes.rotated(shapes.torus(0.02, 0.005, 24, 8), np.pi / 2.0, (1.0, 0.0, 0.0))
        bow = shapes.combine([
            shapes.translated(shapes.rotated(loop, a, (0.0, 0.0, 1.0)), (0.0, 0.0, h + 0.019)) for a in (0.6, -0.6)
        ])
        parts.append(ObjectPart("ribbon", bands, ribbon, collision=False))
        parts.append(ObjectPart("bow", bow, ribbon, collision=False))
    elif kind == "tissue":
        puff = trimesh.creation.icosphere(2, 0.03)
        puff.apply_scale((1.3, 0.6, 0.5))
        parts.append(ObjectPart("tissue", shapes.solid(shapes.translated(puff, (0.0, 0.0, h))),
                                pick_color(ctx.rng, "white"), collision=False))
    return parts


BOX = CategoryDef(
    name="box",
    description="Cardboard or printed box: shipping box, shoe box with lid, gift box, cereal, tissues.",
    variants=(
        dict(name="shipping_small", size=(0.20, 0.15, 0.12), palette="cardboard", kind="tape", mass=0.30),
        dict(name="shoe_box", size=(0.33, 0.19, 0.11), palette="cardboard", kind="lid", lid_palette="print",
             mass=0.45),
        dict(name="gift_cube", size=(0.15, 0.15, 0.15), palette="gift", kind="ribbon", mass=0.30),
        dict(name="cereal", size=(0.19, 0.07, 0.28), palette="print", mass=0.45),
        dict(name="tissue", size=(0.24, 0.12, 0.09), palette="print", kind="tissue", mass=0.20),
        dict(name="pizza", size=(0.33, 0.33, 0.045), palette="cardboard", mass=0.30),
    ),
    build=build_box,
    extent_min=(0.14, 0.065, 0.04),
    extent_max=(0.35, 0.35, 0.30),
    mass_range=(0.10, 0.80),
    friction=0.55,
)


def _sponge_outline(shape: str, lx: float, ly: float) -> np.ndarray:
    if shape == "ellipse":
        return shapes.ellipse(lx / 2.0, ly / 2.0, 48)
    if shape == "disc":
        return shapes.ellipse(lx / 2.0, lx / 2.0, 48)
    pts = shapes.rounded_rectangle(lx, ly, 0.006, per_corner=6)
    if shape == "dogbone":  # pinched waist for the grip
        pts = pts.copy()
        pts[:, 1] *= 1.0 - 0.18 * np.exp(-(pts[:, 0] / (0.3 * lx)) ** 2)
    return pts


def build_sponge(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    lx, ly = ctx.size(p["size"][0]), ctx.size(p["size"][1])
    if p["shape"] == "rounded_block":
        h = ctx.size(p["size"][2])
        block = shapes.rounded_box((lx, ly, h), p["round"], (0.0, 0.0, h / 2.0), subdivisions=2)
        return [ObjectPart("sponge", block, pick_color(ctx.rng, "sponge"))]
    outline = _sponge_outline(p["shape"], lx, ly)
    parts, z = [], 0.0
    for i, (thick, palette) in enumerate(p["layers"]):
        name = "sponge" if i == 0 else "scrubber"
        parts.append(ObjectPart(name, shapes.prism(outline, z, z + thick), pick_color(ctx.rng, palette)))
        z += thick
    return parts


SPONGE = CategoryDef(
    name="sponge",
    description="Cleaning sponge: foam layer with an optional scrub layer on top, several outlines.",
    variants=(
        dict(name="kitchen_two_layer", shape="rect", size=(0.11, 0.07), layers=((0.024, "sponge"), (0.006, "scrubber")),
             mass=0.012),
        dict(name="cellulose_block", shape="rounded_block", size=(0.13, 0.085, 0.035), round=0.008, mass=0.020),
        dict(name="grip_dogbone", shape="dogbone", size=(0.10, 0.065), layers=((0.028, "sponge"), (0.007, "scrubber")),
             mass=0.012),
        dict(name="round_scrub", shape="disc", size=(0.09, 0.09), layers=((0.015, "sponge"), (0.006, "scrubber")),
             mass=0.010),
        dict(name="bath_large", shape="rounded_block", size=(0.16, 0.10, 0.05), round=0.012, mass=0.030),
        dict(name="oval_two_layer", shape="ellipse", size=(0.12, 0.08), layers=((0.022, "sponge"), (0.006, "scrubber")),
             mass=0.012),
    ),
    build=build_sponge,
    extent_min=(0.080, 0.055, 0.018),
    extent_max=(0.170, 0.110, 0.055),
    mass_range=(0.005, 0.060),
    friction=0.9,
)

CATEGORY_DEFS = (LAPTOP, LAMP, BOX, SPONGE)
