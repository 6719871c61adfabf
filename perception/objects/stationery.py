"""Generators for desk stationery: book, notebook, pen.

Books and notebooks lie flat (spine along y on the -x side, or along the top edge), covers and
page blocks are separate parts with their own colours. Pens lie along x, with a flat of a hex
barrel or the clip up.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def _bound_block(
    width: float, length: float, thick: float, cover: float, overhang: float, spine: bool
) -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """Boards (+ spine) and the page block of a flat-lying book, spine on the -x side."""
    hw, hl = width / 2.0, length / 2.0
    boards = [
        shapes.box_between((-hw, -hl, 0.0), (hw, hl, cover)),
        shapes.box_between((-hw, -hl, thick - cover), (hw, hl, thick)),
    ]
    x_pages = -hw
    if spine:
        boards.append(shapes.box_between((-hw, -hl, cover), (-hw + cover, hl, thick - cover)))
        x_pages = -hw + cover
    pages = shapes.box_between((x_pages, -hl + overhang, cover), (hw - overhang, hl - overhang, thick - cover))
    return shapes.combine(boards), pages


def build_book(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    w, l, t = ctx.size(p["width"]), ctx.size(p["length"]), ctx.size(p["thick"])
    cover_mesh, pages = _bound_block(w, l, t, p["cover"], p["overhang"], spine=True)
    return [
        ObjectPart("cover", cover_mesh, pick_color(ctx.rng, p.get("palette", "book_cover"))),
        # The page block lies inside the cover's hull, so it needs no collision of its own.
        ObjectPart("pages", pages, pick_color(ctx.rng, "pages"), collision=False),
    ]


BOOK = CategoryDef(
    name="book",
    description="Book lying flat: boards and spine as one cover part, a page block of paper colour.",
    variants=(
        dict(name="hardcover_novel", width=0.155, length=0.235, thick=0.032, cover=0.0025, overhang=0.003,
             mass=0.55),
        dict(name="paperback", width=0.110, length=0.178, thick=0.022, cover=0.0006, overhang=0.0, mass=0.20),
        dict(name="textbook", width=0.210, length=0.275, thick=0.035, cover=0.0025, overhang=0.003, mass=1.30),
        dict(name="coffee_table", width=0.250, length=0.300, thick=0.025, cover=0.003, overhang=0.004,
             mass=1.50),
        dict(name="dictionary", width=0.160, length=0.240, thick=0.060, cover=0.003, overhang=0.003, mass=1.40),
        dict(name="board_book", width=0.150, length=0.150, thick=0.018, cover=0.003, overhang=0.001,
             palette="card", mass=0.30),
    ),
    build=build_book,
    extent_min=(0.100, 0.140, 0.012),
    extent_max=(0.265, 0.315, 0.065),
    mass_range=(0.10, 2.00),
    friction=0.6,
)


def _spiral(length: float, thick: float, x_center: float, wire: float) -> trimesh.Trimesh:
    """Wire rings along y at ``x_center``, kept within the notebook's thickness."""
    major = thick / 2.0 - wire
    pitch = 0.0085
    n = max(3, int(length / pitch) - 1)
    ys = (np.arange(n) - (n - 1) / 2.0) * pitch
    ring = shapes.rotated(shapes.torus(major, wire, 20, 6), np.pi / 2.0, (1.0, 0.0, 0.0))
    return shapes.combine([shapes.translated(ring, (x_center, y, thick / 2.0)) for y in ys])


def build_notebook(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    w, l, t = ctx.size(p["width"]), ctx.size(p["length"]), ctx.size(p["thick"])
    binding = p["binding"]
    top_edge = p.get("spiral_edge") == "top"
    if top_edge:  # built with the binding on -x, then turned so it lies along +y
        w, l = l, w
    cover_mesh, pages = _bound_block(w, l, t, p["cover"], p["overhang"], spine=binding == "spine")
    cover_color = pick_color(ctx.rng, p.get("palette", "card"))
    parts = [
        ObjectPart("cover", cover_mesh, cover_color),
        ObjectPart("pages", pages, pick_color(ctx.rng, "pages"), collision=False),
    ]
    if binding == "spiral":
        parts.append(ObjectPart("spiral", _spiral(l, t, -w / 2.0 + 0.002, 0.0006), pick_color(ctx.rng, "metal")))
    if p.get("band"):
        band = shapes.box_between((w / 2.0 - 0.025, -l / 2.0, t), (w / 2.0 - 0.017, l / 2.0, t + 0.0008))
        parts.append(ObjectPart("band", band, pick_color(ctx.rng, "dark_metal"), collision=False))
    if top_edge:
        parts = shapes.rotated_parts(parts, -np.pi / 2.0, (0, 0, 1))
    return parts


NOTEBOOK = CategoryDef(
    name="notebook",
    description="Notebook lying flat: card cover, page block, and a wire spiral or a spine.",
    variants=(
        dict(name="spiral_a5", width=0.148, length=0.210, thick=0.012, cover=0.0008, overhang=0.0,
             binding="spiral", mass=0.20),
        dict(name="spiral_a4", width=0.210, length=0.297, thick=0.014, cover=0.0008, overhang=0.0,
             binding="spiral", mass=0.40),
        dict(name="composition", width=0.190, length=0.245, thick=0.010, cover=0.0012, overhang=0.001,
             binding="spine", palette="book_cover", mass=0.30),
        dict(name="memo_pad_top_spiral", width=0.090, length=0.140, thick=0.008, cover=0.0006, overhang=0.0,
             binding="spiral", spiral_edge="top", mass=0.07),
        dict(name="exercise_book", width=0.170, length=0.240, thick=0.004, cover=0.0004, overhang=0.0,
             binding="staple", mass=0.08),
        dict(name="dot_journal", width=0.130, length=0.210, thick=0.018, cover=0.002, overhang=0.002,
             binding="spine", band=True, palette="book_cover", mass=0.30),
    ),
    build=build_notebook,
    extent_min=(0.085, 0.130, 0.003),
    extent_max=(0.230, 0.310, 0.022),
    mass_range=(0.03, 0.60),
    friction=0.6,
)


def build_pen(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Built along +z from the writing end, then laid along x with the clip / a flat up."""
    length, r = ctx.size(p["length"]), p["radius"]
    sections = int(p.get("sections", 24))
    parts: list[ObjectPart] = []
    barrel_color = pick_color(ctx.rng, p["palette"], alpha=p.get("alpha", 1.0))

    front_end = 0.0
    if p.get("front_cap"):
        cap_len, cap_palette = p["front_cap"]
        rc = r + 0.0007
        cap = shapes.revolved([(0.0, 0.0), (0.6 * rc, 0.0), (rc, 0.004), (rc, cap_len), (0.0, cap_len)], 32)
        parts.append(ObjectPart("cap", cap, pick_color(ctx.rng, cap_palette)))
        front_end = 0.6 * cap_len  # the barrel starts inside the cap
        clip_z = (0.012, cap_len - 0.004)
        clip_r = rc
    else:
        tip_len, tip_palette = p["tip"]
        tip = shapes.revolved([(0.0, 0.0), (0.22 * r, 0.0), (0.85 * r, tip_len), (0.0, tip_len)], 24)
        parts.append(ObjectPart("tip", tip, pick_color(ctx.rng, tip_palette)))
        front_end = tip_len
        clip_z = (length - 0.055, length - 0.008)
        clip_r = r

    end_len, end_r, end_palette = p["end"]
    barrel = shapes.revolved([(0.0, front_end), (r, front_end), (r, length - end_len), (0.0, length - end_len)],
                             sections)
    if sections < 12:
        barrel = shapes.rotated(barrel, np.pi / sections, (0, 0, 1))  # a flat faces down (and up)
    parts.append(ObjectPart("barrel", barrel, barrel_color))
    end = shapes.revolved([(0.0, length - end_len), (end_r, length - end_len), (end_r, length - 0.001),
                           (end_r - 0.001, length), (0.0, length)], 24)
    parts.append(ObjectPart("end", end, pick_color(ctx.rng, end_palette)))
    if p.get("ferrule"):
        ferrule = shapes.cylinder(r * 0.95, length - end_len - 0.009, length - end_len + 0.002, sections=24)
        parts.append(ObjectPart("ferrule", ferrule, pick_color(ctx.rng, "metal")))
    if p.get("grip"):
        z0, z1, grip_palette = p["grip"]
        parts.append(ObjectPart("grip", shapes.ring(r - 0.0005, r + 0.0006, z0, z1, 24),
                                pick_color(ctx.rng, grip_palette)))
    if p.get("clip"):
        clip = shapes.box_between((clip_r - 0.0004, -0.0015, clip_z[0]), (clip_r + 0.0012, 0.0015, clip_z[1]))
        parts.append(ObjectPart("clip", clip, pick_color(ctx.rng, p["clip"])))

    squash = float(p.get("squash", 1.0))
    out = []
    for q in parts:
        m = q.mesh.copy()
        if squash != 1.0:
            m.apply_scale((1.0, squash, 1.0))
        # local z (pen axis) -> world -x, local x (clip side) -> world +z
        m = shapes.lay_along_x(m)
        out.append(ObjectPart(q.name, m, q.rgba, q.collision))
    return out


PEN = CategoryDef(
    name="pen",
    description="Pen, pencil or marker lying along x: revolved barrel, tip or cap, end piece, clip.",
    variants=(
        dict(name="ballpoint", length=0.142, radius=0.0048, tip=(0.018, "metal"), end=(0.012, 0.0042, "plastic"),
             clip="metal", palette="plastic", mass=0.008),
        dict(name="hex_pencil", length=0.175, radius=0.0040, sections=6, tip=(0.020, "wood"),
             end=(0.010, 0.0034, "eraser"), ferrule=True, palette="pencil", mass=0.006),
        dict(name="marker", length=0.135, radius=0.0085, front_cap=(0.050, "ink"), end=(0.008, 0.0080, "ink"),
             clip="plastic", palette="white", mass=0.015),
        dict(name="fountain", length=0.140, radius=0.0065, front_cap=(0.060, "dark_metal"),
             end=(0.008, 0.0055, "dark_metal"), clip="gold", palette="ink", mass=0.025),
        dict(name="gel_grip", length=0.145, radius=0.0050, tip=(0.015, "metal"), end=(0.010, 0.0048, "ink"),
             grip=(0.016, 0.045, "dark_metal"), clip="plastic", palette="clear_plastic", alpha=0.7, mass=0.010),
        dict(name="highlighter", length=0.120, radius=0.0085, front_cap=(0.045, "highlighter"),
             end=(0.006, 0.0080, "highlighter"), clip="highlighter", palette="highlighter", squash=0.7,
             mass=0.015),
    ),
    build=build_pen,
    extent_min=(0.110, 0.006, 0.007),
    extent_max=(0.185, 0.020, 0.022),
    mass_range=(0.004, 0.030),
    friction=0.4,
)

CATEGORY_DEFS = (BOOK, NOTEBOOK, PEN)
