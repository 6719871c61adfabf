"""Generators for hand tools and brushes: hammer, screwdriver, brush, toothbrush.

Hammers and screwdrivers lie on their side with the handle along x; where a heavy head or a
thin shaft would leave the piece balanced on one part, :func:`shapes.settled` tilts it onto
the two places a real one would touch. Bristles are tufts built at once
(:func:`shapes.boxes`) and collide, since brushes stand or lie on them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import trimesh

from perception.objects import shapes
from perception.objects.appearance import pick_color
from perception.objects.spec import BuildContext, CategoryDef, ObjectPart


def _y_cylinder(r: float, y0: float, y1: float, x: float, z: float, sections: int = 20) -> trimesh.Trimesh:
    """A cylinder along y (a hammer's face or a mallet's head) centred on (x, z)."""
    m = shapes.rotated(shapes.cylinder(r, y0, y1, sections=sections), -np.pi / 2.0, (1.0, 0.0, 0.0))
    return shapes.translated(m, (x, 0.0, z))


def build_hammer(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Lying on its side: head along y at x = 0, handle along +x, the plane of the claw flat."""
    handle_l, handle_w, handle_t = ctx.size(p["handle"][0]), p["handle"][1], p["handle"][2]
    head_l, head_w, head_t = ctx.size(p["head"][0]), p["head"][1], p["head"][2]
    zc = head_t / 2.0
    style = p["style"]
    head_color = pick_color(ctx.rng, p.get("head_palette", "dark_metal"))
    pieces: list[trimesh.Trimesh] = []
    if style == "mallet":
        pieces.append(_y_cylinder(zc, -head_l / 2.0, head_l / 2.0, 0.0, zc, 24))
    elif style == "club":
        pieces.append(shapes.beveled_slab(lambda a, b: shapes.rounded_rectangle(a, b, 0.004, per_corner=2),
                                          head_w, head_l, head_t, 0.004))
    else:
        y_face = 0.5 * head_l
        # the cheeks (flat sides) span the head's full thickness: the head lies on one
        pieces.append(shapes.box_between((-head_w / 2.0, -0.22 * head_l, 0.0), (head_w / 2.0, 0.12 * head_l, head_t)))
        pieces.append(_y_cylinder(0.36 * head_t, 0.05 * head_l, 0.36 * head_l, 0.0, zc, 16))  # neck
        pieces.append(_y_cylinder(zc, 0.34 * head_l, y_face, 0.0, zc, 20))  # striking face
        if style == "claw":
            a = np.linspace(0.0, 1.0, 10)
            y = -0.2 * head_l - 0.3 * head_l * a
            x = (0.25 * head_w) * a ** 2 * (1.0 if p.get("curved", True) else 0.3)
            path = np.column_stack([x, y, np.full(len(a), zc)])
            pieces.append(shapes.tube(path, np.linspace(0.42, 0.18, 10) * head_w, np.linspace(0.9, 0.6, 10) * zc,
                                      sections=10, binormal_hint=(0.0, 0.0, 1.0)))
        else:  # ball peen
            ball = trimesh.creation.icosphere(2, 0.45 * head_t)
            pieces.append(shapes.solid(shapes.translated(ball, (0.0, -0.36 * head_l, zc))))
    x0 = -0.35 * head_w
    hx, hw, ht = shapes.keyframe_stations([(x0, 0.8 * handle_w, 0.8 * handle_t), (0.3 * handle_l, 0.8 * handle_w,
                                                                                 0.8 * handle_t),
                                           (0.75 * handle_l, handle_w, handle_t),
                                           (0.97 * handle_l, 1.05 * handle_w, handle_t),
                                           (handle_l, 0.85 * handle_w, 0.85 * handle_t)], 10)
    handle = shapes.flat_strip(hx, 0.0, hw, zc, ht, 0.5)
    parts = [ObjectPart("head", shapes.combine(pieces), head_color),
             ObjectPart("handle", handle, pick_color(ctx.rng, p.get("handle_palette", "wood")))]
    if p.get("grip"):
        gx = hx[hx >= 0.45 * handle_l]
        grip = shapes.flat_strip(gx, 0.0, np.interp(gx, hx, hw) + 0.003, zc, np.interp(gx, hx, ht) + 0.003, 0.5)
        parts.append(ObjectPart("grip", grip, pick_color(ctx.rng, p["grip"])))
    return shapes.settled(parts)


HAMMER = CategoryDef(
    name="hammer",
    description="Hammer lying on its side: claw, ball-peen, rubber mallet, club or tack head on a long handle.",
    variants=(
        dict(name="claw_16oz", handle=(0.300, 0.030, 0.024), head=(0.130, 0.026, 0.028), style="claw",
             grip="rubber", mass=0.65),
        dict(name="ball_peen", handle=(0.280, 0.030, 0.024), head=(0.105, 0.026, 0.028), style="ball_peen",
             mass=0.55),
        dict(name="rubber_mallet", handle=(0.270, 0.030, 0.024), head=(0.110, 0.060, 0.060), style="mallet",
             head_palette="rubber", mass=0.45),
        dict(name="club_hammer", handle=(0.220, 0.034, 0.028), head=(0.110, 0.045, 0.045), style="club",
             grip="rubber", mass=1.25),
        dict(name="tack_hammer", handle=(0.230, 0.022, 0.017), head=(0.090, 0.016, 0.018), style="ball_peen",
             mass=0.20),
        dict(name="framing_claw", handle=(0.370, 0.034, 0.027), head=(0.150, 0.030, 0.032), style="claw",
             curved=False, grip="rubber", handle_palette="dark_metal", mass=0.85),
    ),
    build=build_hammer,
    extent_min=(0.225, 0.080, 0.017),
    extent_max=(0.420, 0.160, 0.075),
    mass_range=(0.15, 1.40),
    friction=0.6,
)


def build_screwdriver(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    """Built along +z from the tip, laid along -x on a flat of its hexagonal handle."""
    shaft_l, shaft_r = ctx.size(p["shaft"][0]), p["shaft"][1]
    handle_l, hr = ctx.size(p["handle"][0]), p["handle"][1]
    tip_l = 0.01
    metal = pick_color(ctx.rng, "metal")
    if p["tip"] == "flat":
        pts = np.array([(sx * 0.0004, sy * 1.6 * shaft_r, 0.0) for sx in (-1, 1) for sy in (-1, 1)]
                       + [(sx * shaft_r, sy * shaft_r, tip_l + 0.001) for sx in (-1, 1) for sy in (-1, 1)])
        tip = shapes.lay_along_x(shapes.hull(pts))
    else:
        tip = shapes.revolved_rod([(0.0, 0.0), (0.3 * shaft_r, 0.0), (shaft_r, tip_l + 0.001), (0.0, tip_l + 0.001)], 4)
    z_h = tip_l + shaft_l
    shaft = shapes.revolved_rod([(0.0, tip_l), (shaft_r, tip_l), (shaft_r, z_h + 0.01), (0.0, z_h + 0.01)], 12)
    z_e = z_h + handle_l
    handle = shapes.revolved_rod([(0.0, z_h), (0.45 * hr, z_h), (0.8 * hr, z_h + 0.008), (hr, z_h + 0.25 * handle_l),
                                  (hr, z_e - 0.012), (0.85 * hr, z_e - 0.003), (0.5 * hr, z_e), (0.0, z_e)], 6)
    parts = [ObjectPart("tip", tip, metal), ObjectPart("shaft", shaft, metal),
             ObjectPart("handle", handle, pick_color(ctx.rng, p.get("palette", "plastic")))]
    if p.get("grip"):
        grip = shapes.revolved_rod([(hr - 0.001, z_h + 0.3 * handle_l), (hr + 0.0012, z_h + 0.3 * handle_l),
                                    (hr + 0.0012, z_e - 0.015), (hr - 0.001, z_e - 0.015),
                                    (hr - 0.001, z_h + 0.3 * handle_l)], 6)
        parts.append(ObjectPart("grip", grip, pick_color(ctx.rng, p["grip"])))
    if p.get("insulated"):
        sleeve = shapes.revolved_rod([(0.0, tip_l + 0.012), (shaft_r + 0.0012, tip_l + 0.012),
                                      (shaft_r + 0.0012, z_h + 0.005), (0.0, z_h + 0.005)], 12)
        parts.append(ObjectPart("sleeve", sleeve, pick_color(ctx.rng, "rubber")))
    return shapes.settled(parts)


SCREWDRIVER = CategoryDef(
    name="screwdriver",
    description="Screwdriver lying on a flat of its hexagonal handle: flat or cross tip, steel shaft, grip.",
    variants=(
        dict(name="flathead_medium", shaft=(0.100, 0.0030), handle=(0.100, 0.0150), tip="flat", grip="rubber",
             mass=0.080),
        dict(name="phillips_medium", shaft=(0.100, 0.0030), handle=(0.100, 0.0150), tip="cross", grip="rubber",
             mass=0.080),
        dict(name="stubby", shaft=(0.035, 0.0035), handle=(0.050, 0.0170), tip="cross", mass=0.060),
        dict(name="precision", shaft=(0.050, 0.0015), handle=(0.070, 0.0060), tip="flat", palette="metal",
             mass=0.015),
        dict(name="long_reach", shaft=(0.200, 0.0035), handle=(0.110, 0.0160), tip="flat", grip="rubber",
             mass=0.140),
        dict(name="insulated_electrician", shaft=(0.100, 0.0030), handle=(0.105, 0.0150), tip="flat", insulated=True,
             grip="rubber", mass=0.100),
    ),
    build=build_screwdriver,
    extent_min=(0.090, 0.010, 0.009),
    extent_max=(0.340, 0.040, 0.040),
    mass_range=(0.008, 0.200),
    friction=0.6,
)


def _tufts(x0: float, x1: float, width: float, z0: float, height: float, rows: int, cols: int,
           tuft: float) -> trimesh.Trimesh:
    """A ``rows`` x ``cols`` grid of bristle tufts over x in [x0, x1], ``width`` across."""
    cx, cy = np.meshgrid(np.linspace(x0, x1, cols), np.linspace(-width / 2.0, width / 2.0, rows), indexing="ij")
    lo = np.column_stack([cx.ravel() - tuft / 2.0, cy.ravel() - tuft / 2.0, np.full(cx.size, z0)])
    return shapes.boxes(lo, lo + np.array([tuft, tuft, height]))


def build_brush(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    style = p["style"]
    body_color = pick_color(ctx.rng, p["palette"])
    bristle = pick_color(ctx.rng, p.get("bristle_palette", "bristle"))
    if style == "block":  # scrub, nail and hand brushes stand on their bristles
        length, width, t = ctx.size(p["body"][0]), p["body"][1], p["body"][2]
        bristle_h, rows, cols, bristle_l = p["bristles"]
        outline = lambda a, b: shapes.rounded_rectangle(a, b, 0.4 * min(a, b), per_corner=5)  # noqa: E731
        body = shapes.translated(shapes.beveled_slab(outline, length, width, t, 0.3 * t), (0.0, 0.0, bristle_h))
        x_end = -length / 2.0 + bristle_l * length
        tufts = _tufts(-length / 2.0 + 0.012, x_end - 0.012, width - 0.012, 0.0, bristle_h + 0.002, rows, cols, 0.005)
        return [ObjectPart("body", body, body_color), ObjectPart("bristles", tufts, bristle)]
    if style == "paddle":  # a hair brush lying on its back, pins up
        head_l, head_w, head_t = ctx.size(p["head"][0]), p["head"][1], p["head"][2]
        handle_l, handle_w = ctx.size(p["handle"][0]), p["handle"][1]
        oval = lambda a, b: shapes.ellipse(a / 2.0, b / 2.0, 28)  # noqa: E731
        head = shapes.beveled_slab(oval, head_l, head_w, head_t, 0.004)
        x_h = head_l / 2.0 - 0.01
        hx, hw, ht = shapes.keyframe_stations([(x_h, 0.35 * head_w, head_t), (x_h + 0.3 * handle_l, handle_w, head_t),
                                               (x_h + handle_l - 0.01, handle_w, head_t),
                                               (x_h + handle_l, 0.6 * handle_w, head_t)], 8)
        handle = shapes.flat_strip(hx, 0.0, hw, head_t / 2.0, ht, 0.45)
        pad = shapes.prism(oval(head_l - 0.014, head_w - 0.014), head_t - 0.0005, head_t + 0.002)
        pins = _tufts(-head_l / 2.0 + 0.014, head_l / 2.0 - 0.016, head_w - 0.03, head_t, 0.012, 5, 7, 0.0018)
        return [ObjectPart("head", head, body_color), ObjectPart("handle", handle, body_color),
                ObjectPart("pad", pad, pick_color(ctx.rng, "rubber")), ObjectPart("pins", pins, bristle)]
    if style == "dish":  # a dish brush lying on its round head and the end of its handle
        head_r, head_l = p["head"]
        handle_l, handle_w, handle_t = ctx.size(p["handle"][0]), p["handle"][1], p["handle"][2]
        head = shapes.revolved_rod([(0.0, 0.0), (0.8 * head_r, 0.0), (head_r, 0.006), (head_r, head_l),
                                    (0.0, head_l)], 12)
        hub = shapes.revolved_rod([(0.0, head_l - 0.002), (0.75 * head_r, head_l - 0.002),
                                   (0.75 * head_r, head_l + 0.012), (0.0, head_l + 0.012)], 12)
        z_axis = head_r * np.cos(np.pi / 12)  # the rods' axis height above their resting flat
        x_s, x_end = -head_l - 0.008, -head_l - handle_l
        keys = [(x_end, 0.55 * handle_w, handle_t), (x_end + 0.02, handle_w, handle_t), (x_s, 0.8 * handle_w, handle_t)]

        def z_of(xs: np.ndarray) -> np.ndarray:  # from the table at its end up to the head's axis
            return -z_axis + (z_axis - handle_t / 2.0) * shapes.smooth_step((xs - x_end) / (x_s - x_end))

        handle = shapes.arched_strip(keys, z_of, n=10)
        return [ObjectPart("bristles", head, bristle), ObjectPart("hub", hub, body_color),
                ObjectPart("handle", handle, body_color)]
    # paint brush: a tapered handle, a flattened ferrule and a flat tuft of bristles, lying along x
    handle_l, hr = ctx.size(p["handle"][0]), p["handle"][1]
    ferrule_l, tuft_w, tuft_l = p["ferrule"]
    handle = shapes.revolved_rod([(0.0, 0.0), (0.6 * hr, 0.0), (hr, 0.03), (0.7 * hr, handle_l - 0.01),
                                  (0.5 * hr, handle_l), (0.0, handle_l)], 8)
    flat = 0.45 * hr
    z_f = handle_l
    ferrule = shapes.lay_along_x(shapes.hull(np.array(
        [(sx * hr * 0.9, sy * hr * 0.9, z_f - 0.01) for sx in (-1, 1) for sy in (-1, 1)]
        + [(sx * flat, sy * tuft_w / 2.0, z_f + ferrule_l) for sx in (-1, 1) for sy in (-1, 1)])))
    tuft = shapes.lay_along_x(shapes.hull(np.array(
        [(sx * 0.9 * flat, sy * 0.48 * tuft_w, z_f + ferrule_l - 0.004) for sx in (-1, 1) for sy in (-1, 1)]
        + [(sx * 0.3 * flat, sy * 0.45 * tuft_w, z_f + ferrule_l + tuft_l) for sx in (-1, 1) for sy in (-1, 1)])))
    parts = [ObjectPart("handle", handle, body_color), ObjectPart("ferrule", ferrule, pick_color(ctx.rng, "metal")),
             ObjectPart("bristles", tuft, bristle)]
    return shapes.settled(parts)


BRUSH = CategoryDef(
    name="brush",
    description="Brush: scrub or nail brush on its bristles, hair brush, dish brush, paint brush, hand brush.",
    variants=(
        dict(name="scrub_block", style="block", body=(0.150, 0.060, 0.025), bristles=(0.022, 4, 10, 1.0),
             palette="wood", mass=0.12),
        dict(name="hair_paddle", style="paddle", head=(0.100, 0.075, 0.012), handle=(0.130, 0.028), palette="plastic",
             bristle_palette="dark_metal", mass=0.12),
        dict(name="dish_round_head", style="dish", head=(0.026, 0.040), handle=(0.190, 0.022, 0.012),
             palette="plastic", mass=0.06),
        dict(name="paint_flat", style="paint", handle=(0.170, 0.0055), ferrule=(0.030, 0.032, 0.045),
             palette="wood", bristle_palette="bristle", mass=0.03),
        dict(name="nail_brush", style="block", body=(0.090, 0.035, 0.020), bristles=(0.016, 3, 7, 1.0),
             palette="plastic", mass=0.04),
        dict(name="dustpan_hand_brush", style="block", body=(0.280, 0.045, 0.028), bristles=(0.035, 4, 10, 0.68),
             palette="plastic", mass=0.15),
    ),
    build=build_brush,
    extent_min=(0.084, 0.030, 0.009),
    extent_max=(0.300, 0.080, 0.070),
    mass_range=(0.02, 0.25),
    friction=0.7,
)


def build_toothbrush(p: Mapping[str, Any], ctx: BuildContext) -> list[ObjectPart]:
    body_color = pick_color(ctx.rng, p["palette"])
    bristle = pick_color(ctx.rng, p.get("bristle_palette", "bristle"))
    if p.get("electric"):
        body_l, body_r = ctx.size(p["body"][0]), p["body"][1]
        neck_l = p["neck"]
        body = shapes.revolved_rod([(0.0, 0.0), (0.8 * body_r, 0.0), (body_r, 0.01), (body_r, 0.7 * body_l),
                                    (0.7 * body_r, body_l), (0.0, body_l)], 12)
        neck = shapes.revolved_rod([(0.0, body_l - 0.005), (0.0045, body_l - 0.005), (0.0035, body_l + neck_l),
                                    (0.0, body_l + neck_l)], 12)
        z_axis = body_r * np.cos(np.pi / 12)
        x_head = -(body_l + neck_l - 0.006)
        cup = shapes.cylinder(0.007, z_axis - 0.005, z_axis + 0.002, (x_head, 0.0), sections=16)
        tuft = shapes.cylinder(0.0062, z_axis + 0.0015, z_axis + 0.011, (x_head, 0.0), sections=16)
        shift = (0.0, 0.0, z_axis)  # the rods are built about the axis at z = 0
        parts = [ObjectPart("body", shapes.translated(body, shift), body_color),
                 ObjectPart("neck", shapes.translated(neck, shift), pick_color(ctx.rng, "white")),
                 ObjectPart("head", cup, pick_color(ctx.rng, "white")), ObjectPart("bristles", tuft, bristle)]
        button = shapes.cylinder(0.004, 2 * z_axis - 0.002, 2 * z_axis + 0.0008, (-0.62 * body_l, 0.0), sections=12)
        parts.append(ObjectPart("button", button, pick_color(ctx.rng, "rubber"), collision=False))
        return shapes.settled(parts)
    length = ctx.size(p["length"])
    head_l, head_w, t = p["head"]
    neck_w, end_w, handle_t = p["handle"]
    x0, x_end = -length / 2.0, length / 2.0
    x_neck = x0 + head_l
    x_peak = x_neck + 0.25 * (x_end - x_neck)

    def z_of(xs: np.ndarray) -> np.ndarray:
        return shapes.arch(xs, x_neck, 0.0, x_peak, p.get("rise", 0.004), x_end)

    keys = [(x0, 0.7 * head_w, t), (x0 + 0.006, head_w, t), (x_neck - 0.004, 0.9 * head_w, t)]
    keys += shapes.handle_keys(x_neck + 0.012, x_end, neck_w, end_w, 0.8 * handle_t, handle_t)
    body = shapes.arched_strip(keys, z_of, n=16, roundness=0.5)
    rows, cols = p["tufts"]
    tufts = _tufts(x0 + 0.004, x_neck - 0.006, head_w - 0.004, t - 0.001, p.get("bristle_h", 0.011), rows, cols,
                   0.0022)
    parts = [ObjectPart("body", body, body_color), ObjectPart("bristles", tufts, bristle)]
    if p.get("grip"):
        gx = np.linspace(x_neck + 0.35 * (x_end - x_neck), x_end - 0.02, 6)
        grip = shapes.flat_strip(gx, 0.0, 0.6 * end_w, z_of(gx) + handle_t, 0.0016, 0.45)
        parts.append(ObjectPart("grip", grip, pick_color(ctx.rng, p["grip"]), collision=False))
    return parts


TOOTHBRUSH = CategoryDef(
    name="toothbrush",
    description="Toothbrush lying on its back, bristles up: arched manual handle or an electric body.",
    variants=(
        dict(name="manual_adult", length=0.185, head=(0.028, 0.011, 0.0045), handle=(0.005, 0.013, 0.008),
             tufts=(3, 8), grip="rubber", palette="plastic", mass=0.018),
        dict(name="kids", length=0.145, head=(0.022, 0.010, 0.0045), handle=(0.006, 0.016, 0.010), tufts=(3, 6),
             palette="plastic", mass=0.012),
        dict(name="bamboo", length=0.190, head=(0.027, 0.012, 0.0050), handle=(0.007, 0.013, 0.0065), tufts=(3, 8),
             rise=0.002, palette="wood", bristle_palette="bristle", mass=0.015),
        dict(name="travel_compact", length=0.160, head=(0.025, 0.011, 0.0045), handle=(0.006, 0.012, 0.0075),
             tufts=(3, 7), palette="clear_plastic", mass=0.012),
        dict(name="soft_compact_head", length=0.180, head=(0.024, 0.012, 0.0050), handle=(0.005, 0.014, 0.0085),
             tufts=(4, 7), grip="rubber", palette="plastic", mass=0.020),
        dict(name="electric", electric=True, body=(0.180, 0.0140), neck=0.055, palette="white", mass=0.120),
    ),
    build=build_toothbrush,
    extent_min=(0.135, 0.010, 0.010),
    extent_max=(0.250, 0.032, 0.035),
    mass_range=(0.008, 0.160),
    friction=0.5,
)

CATEGORY_DEFS = (HAMMER, SCREWDRIVER, BRUSH, TOOTHBRUSH)
