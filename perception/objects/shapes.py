"""Shared boolean-free shape helpers that each return one closed, outward-wound mesh.

Everything is built from revolved profiles, cross-sections skinned by :func:`loft` (tubes,
strips, bands, open containers), extruded star-shaped polygons and convex hulls, so no boolean
engine (manifold3d) is needed and every result is watertight by construction; :func:`solid`
checks that and fixes the winding sign. A few helpers work on whole objects' parts
(:func:`settled`, :func:`rotated_parts`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import trimesh
from scipy.spatial import ConvexHull
from trimesh.creation import revolve as _revolve

from perception.objects.spec import ObjectPart


def _closed_and_consistent(faces: np.ndarray) -> bool:
    """Every directed edge occurs once and so does its reverse: each edge is shared by exactly
    two faces (watertight) that run it in opposite directions (consistent winding). The same
    test as trimesh's ``is_watertight and is_winding_consistent``, in a few array operations."""
    f = np.asarray(faces, dtype=np.int64)
    n = int(f.max()) + 1
    a, b = f.ravel(), f[:, [1, 2, 0]].ravel()
    fwd, rev = np.sort(a * n + b), np.sort(b * n + a)
    return bool(np.all(fwd[1:] != fwd[:-1]) and np.array_equal(fwd, rev))


def _signed_volume(mesh: trimesh.Trimesh) -> float:
    t = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def solid(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Return ``mesh`` with outward normals; raise if it is not a closed, consistent surface."""
    if len(mesh.faces) == 0 or not _closed_and_consistent(mesh.faces):
        raise ValueError("generated mesh is not a closed, consistently wound surface")
    volume = _signed_volume(mesh)
    if volume < 0:
        mesh.invert()
    if not abs(volume) > 0:
        raise ValueError("generated mesh has no volume")
    return mesh


def translated(mesh: trimesh.Trimesh, xyz: Sequence[float]) -> trimesh.Trimesh:
    out = mesh.copy()
    out.apply_translation(np.asarray(xyz, dtype=float))
    return out


def rotated(
    mesh: trimesh.Trimesh,
    angle: float,
    axis: Sequence[float],
    point: Sequence[float] = (0.0, 0.0, 0.0),
) -> trimesh.Trimesh:
    """A copy of ``mesh`` rotated by ``angle`` (rad) about ``axis`` through ``point``."""
    out = mesh.copy()
    out.apply_transform(trimesh.transformations.rotation_matrix(angle, axis, point))
    return out


def combine(meshes: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Several closed meshes as one part; components stay separate, so it stays watertight."""
    return trimesh.util.concatenate(list(meshes))


def box(extents: Sequence[float], center: Sequence[float] = (0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    m = trimesh.creation.box(extents=np.asarray(extents, dtype=float))
    return solid(translated(m, center))


def box_between(lo: Sequence[float], hi: Sequence[float]) -> trimesh.Trimesh:
    """Axis-aligned box given by its min and max corners."""
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return box(hi_a - lo_a, (lo_a + hi_a) / 2.0)


def rounded_box(
    extents: Sequence[float],
    radius: float,
    center: Sequence[float] = (0.0, 0.0, 0.0),
    subdivisions: int = 1,
) -> trimesh.Trimesh:
    """A box with all edges rounded by ``radius``: the convex hull of eight corner spheres."""
    ext = np.asarray(extents, dtype=float)
    r = float(min(radius, 0.49 * ext.min()))
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=r).vertices
    half = ext / 2.0 - r
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    pts = (corners[:, None, :] + sphere[None, :, :]).reshape(-1, 3)
    # Icosphere vertices lie on the sphere but the hull's flat faces cut inside it: stretch so
    # the box keeps its stated extents exactly.
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pts = (pts - (lo + hi) / 2.0) * (ext / (hi - lo))
    hull = trimesh.convex.convex_hull(pts)
    return solid(translated(hull, center))


def revolved(profile: Sequence[Sequence[float]], sections: int = 64) -> trimesh.Trimesh:
    """Revolve a (radius, z) profile about the z axis.

    The profile must either start and end on the axis (radius 0) or be a closed loop (first
    point repeated last); both give a closed solid.
    """
    pts = np.asarray(profile, dtype=float)
    return solid(_revolve(pts, sections=sections))


def cylinder(
    radius: float,
    z0: float,
    z1: float,
    xy: Sequence[float] = (0.0, 0.0),
    sections: int = 48,
) -> trimesh.Trimesh:
    """Cylinder along z from ``z0`` to ``z1`` centred on ``xy``."""
    m = revolved([(0.0, z0), (radius, z0), (radius, z1), (0.0, z1)], sections)
    return translated(m, (xy[0], xy[1], 0.0))


def ring(r_in: float, r_out: float, z0: float, z1: float, sections: int = 64) -> trimesh.Trimesh:
    """A thick-walled tube (annulus) along z: a label band, a lamp's drum shade, a rim."""
    loop = [(r_in, z0), (r_out, z0), (r_out, z1), (r_in, z1), (r_in, z0)]
    return revolved(loop, sections)


def cup_shell(
    r_bottom: float,
    r_top: float,
    height: float,
    wall: float,
    bottom: float,
    sections: int = 64,
    chamfer: float = 0.0,
) -> trimesh.Trimesh:
    """An open-topped (possibly tapered) vessel standing on z = 0, wall ``wall`` thick."""
    c = min(chamfer, 0.5 * bottom, 0.5 * r_bottom)
    inner_b = max(r_bottom - wall, 1e-4)
    prof = [(0.0, 0.0)]
    if c > 0:
        prof += [(r_bottom - c, 0.0), (r_bottom, c)]
    else:
        prof += [(r_bottom, 0.0)]
    prof += [(r_top, height), (r_top - wall, height), (inner_b, bottom), (0.0, bottom)]
    return revolved(prof, sections)


def torus(major: float, minor: float, major_sections: int = 32, minor_sections: int = 12) -> trimesh.Trimesh:
    """Torus about the z axis, centred at the origin."""
    return solid(trimesh.creation.torus(major, minor, major_sections=major_sections, minor_sections=minor_sections))


def tube(
    path: np.ndarray,
    radius: float | np.ndarray,
    radius_b: float | np.ndarray | None = None,
    sections: int = 12,
    binormal_hint: Sequence[float] = (0.0, 1.0, 0.0),
) -> trimesh.Trimesh:
    """A capped tube swept along a polyline (a mug handle, a lamp arm, a hammer's claw).

    The cross-section is an ellipse with semi-axes ``radius`` (in the path's bending plane)
    and ``radius_b`` (along ``binormal_hint``, which must never be parallel to the path);
    either may be one value per path point, for a tapering tube.
    """
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        raise ValueError("a tube needs at least two path points")
    n = len(path)
    ra = np.broadcast_to(np.asarray(radius, dtype=float), (n,))
    rb = ra if radius_b is None else np.broadcast_to(np.asarray(radius_b, dtype=float), (n,))
    tangents = np.gradient(path, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    hint = np.asarray(binormal_hint, dtype=float)
    binormals = hint - tangents * (tangents @ hint)[:, None]
    binormals /= np.linalg.norm(binormals, axis=1, keepdims=True)
    normals = np.cross(binormals, tangents)
    phi = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    ca, sb = ra[:, None] * np.cos(phi)[None, :], rb[:, None] * np.sin(phi)[None, :]
    rings = path[:, None, :] + ca[:, :, None] * normals[:, None, :] + sb[:, :, None] * binormals[:, None, :]
    return loft(rings, centers=(path[0], path[-1]))


def loft(
    rings: np.ndarray,
    centers: tuple[Sequence[float], Sequence[float]] | None = None,
    closed: bool = False,
) -> trimesh.Trimesh:
    """Skin a stack of ``(n, k, 3)`` cross-section rings into one closed surface.

    Consecutive rings are joined by quads. The first and last ring are capped by a fan from
    ``centers`` (default: each ring's mean), so each end ring must be star-shaped about its
    centre; with ``closed`` the last ring joins the first instead (a band: torus topology).
    """
    rings = np.asarray(rings, dtype=float)
    n, k = rings.shape[:2]
    j, jn = np.arange(k), (np.arange(k) + 1) % k
    i = np.arange(n if closed else n - 1)[:, None]
    a, b = i * k + j, i * k + jn
    c, d = ((i + 1) % n) * k + j, ((i + 1) % n) * k + jn
    faces = np.stack([np.stack([a, b, d], -1), np.stack([a, d, c], -1)], axis=2).reshape(-1, 3)
    verts = rings.reshape(-1, 3)
    if not closed:
        c0, c1 = (rings[0].mean(axis=0), rings[-1].mean(axis=0)) if centers is None else centers
        start, end, last = n * k, n * k + 1, (n - 1) * k
        caps = np.stack([np.stack([np.full(k, start), jn, j], -1),
                         np.stack([np.full(k, end), last + j, last + jn], -1)], axis=1).reshape(-1, 3)
        verts = np.vstack([verts, c0, c1])
        faces = np.vstack([faces, caps])
    return solid(trimesh.Trimesh(verts, faces, process=False))


def prism(polygon: np.ndarray, z0: float, z1: float) -> trimesh.Trimesh:
    """Extrude a polygon that is star-shaped about its centroid from ``z0`` to ``z1``."""
    poly = np.asarray(polygon, dtype=float)
    area2 = np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    if area2 < 0:
        poly = poly[::-1]
    n = len(poly)
    c = poly.mean(axis=0)
    bottom = np.column_stack([poly, np.full(n, z0)])
    top = np.column_stack([poly, np.full(n, z1)])
    verts = np.vstack([bottom, top, [c[0], c[1], z0], [c[0], c[1], z1]])
    cb, ct = 2 * n, 2 * n + 1
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, n + j), (i, n + j, n + i), (cb, j, i), (ct, n + i, n + j)]
    return solid(trimesh.Trimesh(verts, np.asarray(faces), process=False))


def rounded_rectangle(width: float, depth: float, radius: float, per_corner: int = 6) -> np.ndarray:
    """Counter-clockwise outline of a ``width`` x ``depth`` rectangle with round corners."""
    r = min(radius, 0.49 * min(width, depth))
    hx, hy = width / 2.0 - r, depth / 2.0 - r
    pts = []
    for cx, cy, a0 in ((hx, hy, 0.0), (-hx, hy, 0.5 * np.pi), (-hx, -hy, np.pi), (hx, -hy, 1.5 * np.pi)):
        for a in np.linspace(a0, a0 + 0.5 * np.pi, per_corner):
            pts.append((cx + r * np.cos(a), cy + r * np.sin(a)))
    return np.asarray(pts)


def ellipse(a: float, b: float, n: int = 40) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


def frame_from_z(direction: Sequence[float]) -> np.ndarray:
    """4x4 rotation taking +z onto ``direction`` (used to aim shades and arms)."""
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, d)
    s = np.linalg.norm(axis)
    if s < 1e-9:
        return np.eye(4) if d[2] > 0 else trimesh.transformations.rotation_matrix(np.pi, [1, 0, 0])
    return trimesh.transformations.rotation_matrix(np.arctan2(s, d[2]), axis / s)


def lay_along_x(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """A part built along +z (a pen, a screwdriver) turned to lie along -x; local +x goes up."""
    return rotated(mesh, -np.pi / 2.0, (0.0, 1.0, 0.0))


def hull(points: np.ndarray) -> trimesh.Trimesh:
    """The convex hull of ``points`` as a solid (wedges, tapered blocks, spouts).

    Straight from Qhull, each triangle turned to its facet's outward normal: several times
    faster than ``trimesh.convex.convex_hull``, which also repairs meshes it need not here.
    """
    pts = np.asarray(points, dtype=float)
    h = ConvexHull(pts)
    used = np.unique(h.simplices)
    remap = np.full(len(pts), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    faces = remap[h.simplices]
    verts = pts[used]
    tri = verts[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = np.einsum("ij,ij->i", normals, h.equations[:, :3]) < 0
    faces[flip] = faces[flip][:, ::-1]
    return solid(trimesh.Trimesh(verts, faces, process=False))


_UNIT_BOX = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
_UNIT_BOX_VERTS = np.asarray(_UNIT_BOX.vertices) + 0.5
_UNIT_BOX_FACES = np.asarray(_UNIT_BOX.faces)


def boxes(lo: np.ndarray, hi: np.ndarray) -> trimesh.Trimesh:
    """Many axis-aligned boxes (min / max corners, ``(m, 3)`` each) as one mesh of separate
    closed components: key caps, tines, tick marks, built at once instead of one mesh each."""
    lo, hi = np.atleast_2d(np.asarray(lo, dtype=float)), np.atleast_2d(np.asarray(hi, dtype=float))
    if lo.shape != hi.shape or np.any(hi <= lo):
        raise ValueError("boxes need matching (m, 3) corners with hi > lo")
    verts = lo[:, None, :] + _UNIT_BOX_VERTS[None, :, :] * (hi - lo)[:, None, :]
    faces = _UNIT_BOX_FACES[None, :, :] + 8 * np.arange(len(lo))[:, None, None]
    return solid(trimesh.Trimesh(verts.reshape(-1, 3), faces.reshape(-1, 3), process=False))


def loop_handle(
    x_low: float,
    x_high: float,
    z_low: float,
    z_high: float,
    reach: float,
    thick: float,
    width: float,
    samples: int = 28,
    sections: int = 14,
) -> trimesh.Trimesh:
    """A handle in the xz plane on the +x side: a half-ellipse from (x_low, z_low) out by
    ``reach`` and back to (x_high, z_high); its ends are horizontal so they sink into a wall."""
    phi = np.linspace(0.0, np.pi, samples)
    x_base = x_low + (x_high - x_low) * (1.0 - np.cos(phi)) / 2.0
    x = x_base + reach * np.sin(phi)
    zc, h = (z_low + z_high) / 2.0, (z_high - z_low) / 2.0
    z = zc - h * np.cos(phi)
    path = np.column_stack([x, np.zeros_like(x), z])
    return tube(path, thick, width, sections=sections, binormal_hint=(0.0, 1.0, 0.0))


def side_loops(r: float, z_low: float, z_high: float, reach: float, thick: float, width: float) -> trimesh.Trimesh:
    """Two :func:`loop_handle` s on opposite sides (+x and -x) of a wall of radius ``r``: a
    pot's or a basket's handles."""
    loop = loop_handle(r, r, z_low, z_high, reach, thick, width, samples=16, sections=10)
    return combine([loop, rotated(loop, np.pi, (0.0, 0.0, 1.0))])


def flat_strip(
    x: Sequence[float],
    y: Sequence[float] | float,
    width: Sequence[float] | float,
    z: Sequence[float] | float,
    thick: Sequence[float] | float,
    roundness: float = 0.45,
    per_corner: int = 3,
) -> trimesh.Trimesh:
    """A flat, elongated piece along x (a blade, a utensil's handle, a ruler).

    At station ``x[i]`` the cross-section is a rounded rectangle ``width[i]`` (along y) by
    ``thick[i]`` (along z) centred on ``(y[i], z[i])``; ``roundness`` is the corner radius as
    a fraction of the smaller side (0.5 gives round edges). Scalars apply to every station.
    """
    xs = np.asarray(x, dtype=float)
    n = len(xs)
    y_, w_, z_, t_ = (np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in (y, width, z, thick))
    rings = []
    for i in range(n):
        sec = rounded_rectangle(w_[i], t_[i], roundness * min(w_[i], t_[i]), per_corner)
        rings.append(np.column_stack([np.full(len(sec), xs[i]), y_[i] + sec[:, 0], z_[i] + sec[:, 1]]))
    return loft(np.asarray(rings))


_EXTRUDE_AXES = {
    # prism builds (u, v, w) with w the extrusion axis; rows say where each world axis comes from
    "x": np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float),  # outline in (y, z)
    "y": np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float),  # outline in (x, z)
}


def extruded(outline: np.ndarray, lo: float, hi: float, axis: str) -> trimesh.Trimesh:
    """Extrude a star-shaped side outline along ``axis`` from ``lo`` to ``hi``: along "x" the
    outline is drawn in (y, z) (a triangular scale ruler), along "y" in (x, z) (a stapler's
    side profile)."""
    m = prism(np.asarray(outline, dtype=float), lo, hi)
    m.apply_transform(_EXTRUDE_AXES[axis])
    if m.volume < 0:
        m.invert()
    return solid(m)


def beveled_slab(
    outline: Callable[[float, float], np.ndarray],
    width: float,
    depth: float,
    thick: float,
    bevel: float,
) -> trimesh.Trimesh:
    """A slab of any convex outline on z = 0 with its top and bottom edges bevelled by
    ``bevel`` (a phone, a remote, a folded towel): outline rings inset at the faces."""
    b = min(bevel, 0.45 * thick, 0.45 * min(width, depth))
    rings = [(width - 2 * b, depth - 2 * b, 0.0), (width, depth, b), (width, depth, thick - b),
             (width - 2 * b, depth - 2 * b, thick)]
    return loft(np.asarray([np.column_stack([outline(w, d), np.full(len(outline(w, d)), z)]) for w, d, z in rings]))


def outline_band(
    outline: Callable[[float, float], np.ndarray],
    width: float,
    depth: float,
    band: float,
    z0: float,
    z1: float,
) -> trimesh.Trimesh:
    """A closed band of ``outline(width, depth)`` from ``z0`` to ``z1``, ``band`` wide inwards:
    a basket's woven rim, a board's juice groove, a towel's border."""
    inner = outline(width - 2 * band, depth - 2 * band)
    outer = outline(width, depth)
    rings = [(outer, z0), (outer, z1), (inner, z1), (inner, z0)]
    return loft(np.asarray([np.column_stack([xy, np.full(len(xy), z)]) for xy, z in rings]), closed=True)


def smooth_step(s: np.ndarray) -> np.ndarray:
    """0 -> 1 on [0, 1], flat at both ends (so profiles built from it have no kinks)."""
    return 0.5 - 0.5 * np.cos(np.pi * np.clip(s, 0.0, 1.0))


def arch(xs: np.ndarray, x_a: float, z_a: float, x_b: float, z_b: float, x_end: float) -> np.ndarray:
    """Bottom heights of an arched utensil along x: ``z_a`` up to ``x_a``, rising to ``z_b`` at
    ``x_b``, back down to 0 at ``x_end`` (where the handle's end rests on the table)."""
    up = z_a + (z_b - z_a) * smooth_step((xs - x_a) / (x_b - x_a))
    down = z_b * (1.0 - smooth_step((xs - x_b) / (x_end - x_b)))
    return np.where(xs <= x_b, up, down)


def keyframe_stations(keys: Sequence[Sequence[float]], n: int) -> tuple[np.ndarray, ...]:
    """Stations along x through ``(x, a, b, ...)`` keyframes: ``n`` even ones plus the keys;
    returns x and every other column interpolated there."""
    k = np.asarray(keys, dtype=float)
    xs = np.unique(np.concatenate([np.linspace(k[0, 0], k[-1, 0], n), k[:, 0]]))
    return (xs, *(np.interp(xs, k[:, 0], k[:, c]) for c in range(1, k.shape[1])))


def handle_keys(x0: float, x1: float, neck_w: float, end_w: float, t0: float, t1: float) -> list[tuple[float, ...]]:
    """(x, width, thick) keyframes of a handle from a narrow neck at ``x0`` to a rounded end at ``x1``."""
    lh = x1 - x0
    return [(x0, neck_w, t0), (x0 + 0.3 * lh, 0.5 * (neck_w + end_w), t1), (x1 - 0.15 * lh, end_w, t1),
            (x1 - 0.04 * lh, 0.85 * end_w, t1), (x1, 0.45 * end_w, t1)]


def arched_strip(
    keys: Sequence[Sequence[float]],
    z_of: Callable[[np.ndarray], np.ndarray],
    n: int = 16,
    roundness: float = 0.45,
) -> trimesh.Trimesh:
    """A :func:`flat_strip` through (x, width, thick) keyframes whose bottom follows ``z_of(x)``."""
    xs, w, t = keyframe_stations(keys, n)
    return flat_strip(xs, 0.0, w, z_of(xs) + t / 2.0, t, roundness)


def superellipsoid(
    extents: Sequence[float],
    e_vertical: float = 1.0,
    e_horizontal: float = 1.0,
    n_lat: int = 10,
    n_lon: int = 24,
    flat_bottom: float = 0.0,
    flat_top: float = 0.0,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    warp: Callable[[np.ndarray], np.ndarray] | None = None,
) -> trimesh.Trimesh:
    """A soft convex blob (cushion, mouse shell, bag body) resting on z = 0, centred in xy.

    The hull of a superellipsoid point set: exponents below 1 square it off, up to 2 pinch
    it. ``flat_bottom`` / ``flat_top`` cut that fraction of the half-height off flat (a
    cushion squashed by its own weight); ``noise`` jitters every point's radius by up to that
    fraction (crumpled plastic), seeded by ``rng``. The result keeps ``extents`` exactly;
    ``warp`` may then move the points (taper a mouse, lean a bag) before the hull is taken.
    """
    ext = np.asarray(extents, dtype=float)
    eta = np.linspace(-0.5 * np.pi, 0.5 * np.pi, n_lat + 2)[1:-1]
    om = np.linspace(0.0, 2.0 * np.pi, n_lon, endpoint=False)
    eta, om = np.meshgrid(eta, om, indexing="ij")

    def sp(v: np.ndarray, e: float) -> np.ndarray:
        return np.sign(v) * np.abs(v) ** e

    pts = np.column_stack([
        (sp(np.cos(eta), e_vertical) * sp(np.cos(om), e_horizontal)).ravel(),
        (sp(np.cos(eta), e_vertical) * sp(np.sin(om), e_horizontal)).ravel(),
        sp(np.sin(eta), e_vertical).ravel(),
    ])
    pts = np.vstack([pts, [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]])
    if noise > 0.0:
        if rng is None:
            raise ValueError("superellipsoid noise needs an rng")
        pts *= 1.0 + rng.uniform(-noise, noise, (len(pts), 1))
    pts[:, 2] = np.clip(pts[:, 2], -1.0 + flat_bottom, 1.0 - flat_top)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pts = (pts - (lo + hi) / 2.0) * (ext / (hi - lo)) + np.array([0.0, 0.0, ext[2] / 2.0])
    return hull(pts if warp is None else warp(pts))


def top_height(convex: trimesh.Trimesh, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Height of a convex mesh's upper surface above points (x, y) inside its footprint, from
    its face planes: for laying buttons, seams and labels onto a curved shell."""
    n = np.asarray(convex.face_normals)
    d = np.einsum("ij,ij->i", n, np.asarray(convex.vertices)[np.asarray(convex.faces)[:, 0]])
    up = n[:, 2] > 1e-6
    n, d = n[up], d[up]
    x, y = np.atleast_1d(x), np.atleast_1d(y)
    return np.min((d[None, :] - n[None, :, 0] * x[:, None] - n[None, :, 1] * y[:, None]) / n[None, :, 2], axis=1)


def open_container(
    outline: Callable[[float, float], np.ndarray],
    width: float,
    depth: float,
    height: float,
    wall: float,
    bottom: float,
    top_scale: float = 1.0,
) -> trimesh.Trimesh:
    """An open-topped container of any convex outline (tray, basket, rectangular vessel).

    ``outline(w, d)`` returns a counter-clockwise polygon of the same point count for any
    size; the walls flare by ``top_scale`` (top outline / bottom outline) and are ``wall``
    thick, the floor ``bottom`` thick.
    """
    ws, ds = width * top_scale, depth * top_scale
    inner_b = 1.0 - (1.0 - top_scale) * bottom / height  # inner floor follows the flare
    rings = [
        (outline(width, depth), 0.0),
        (outline(ws, ds), height),
        (outline(ws - 2 * wall, ds - 2 * wall), height),
        (outline(width * inner_b - 2 * wall, depth * inner_b - 2 * wall), bottom),
    ]
    return loft(np.asarray([np.column_stack([xy, np.full(len(xy), z)]) for xy, z in rings]))


def vessel(outer: Sequence[Sequence[float]], wall: float, bottom: float, sections: int = 32) -> trimesh.Trimesh:
    """An open vessel of any outer (radius, z) profile (vase, pot, glass), z increasing from
    the foot (z = 0) to the rim; the wall is ``wall`` thick measured across, the floor
    ``bottom`` thick."""
    prof = np.asarray(outer, dtype=float)
    if np.any(np.diff(prof[:, 1]) <= 0) or prof[0, 1] != 0.0:
        raise ValueError("a vessel profile starts at z = 0 and rises strictly")
    zs = np.concatenate([[bottom], prof[prof[:, 1] > bottom, 1]])
    inner = np.column_stack([np.interp(zs, prof[:, 1], prof[:, 0]) - wall, zs])
    if np.any(inner[:, 0] <= 0):
        raise ValueError("vessel wall is thicker than its radius")
    return revolved([(0.0, 0.0), *prof, *inner[::-1], (0.0, bottom)], sections)


def revolved_rod(profile: Sequence[Sequence[float]], sections: int) -> trimesh.Trimesh:
    """A revolved (radius, z) rod turned to lie along x with a flat (or, for many sections,
    an edge) on the table: a screwdriver handle, a furled umbrella, a rolled towel."""
    m = revolved(profile, sections)
    return lay_along_x(rotated(m, np.pi / sections, (0.0, 0.0, 1.0)))


def flared_profile(
    r_bottom: float, r_top: float, height: float, corner: float, n: int = 5
) -> list[tuple[float, float]]:
    """Outer (radius, z) profile of a pan, pot or tumbler: a rounded bottom corner of radius
    ``corner`` then a straight (possibly flared) wall up to the rim; starts at z = 0."""
    c = min(corner, 0.9 * r_bottom, 0.9 * height)
    a = np.linspace(0.0, 0.5 * np.pi, n)
    pts = [(r_bottom - c + c * np.sin(t), c * (1.0 - np.cos(t))) for t in a]
    return pts + [(r_top, height)]


def spout(r: float, z_top: float, width: float, length: float, drop: float) -> trimesh.Trimesh:
    """A pouring lip on the -x side of a rim of radius ``r`` at ``z_top``: a wedge rooted just
    inside the wall and reaching ``length`` beyond it."""
    x_in, x_out = -r + 0.006, -r - length
    pts = [(x_in, s * width / 2.0, z) for s in (-1, 1) for z in (z_top - drop, z_top)]
    pts += [(x_out, s * 0.25 * width, z_top + 0.003) for s in (-1, 1)] + [(x_out, 0.0, z_top - 0.3 * drop)]
    return hull(np.asarray(pts))


def loop_ring(a: float, b: float, r_in_plane: float, r_z: float, n: int = 24, k: int = 8) -> trimesh.Trimesh:
    """A closed ring lying flat around the ellipse with semi-axes ``a`` (x) and ``b`` (y),
    centred at the origin: a scissors' finger loop. Its cross-section is ``r_in_plane`` across
    and ``r_z`` high, so flattened loops keep a constant tube width (a scaled torus would not)."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    centre = np.column_stack([a * np.cos(t), b * np.sin(t), np.zeros(n)])
    normal = np.column_stack([b * np.cos(t), a * np.sin(t), np.zeros(n)])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    phi = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    rings = (centre[:, None, :] + r_in_plane * np.cos(phi)[None, :, None] * normal[:, None, :]
             + r_z * np.sin(phi)[None, :, None] * np.array([0.0, 0.0, 1.0]))
    return loft(rings, closed=True)


def settle_pitch(meshes: Sequence[trimesh.Trimesh], supports: Sequence[trimesh.Trimesh]) -> float:
    """The rotation about y (rad) that lays a long object on the table as gravity would: onto
    the edge of its side silhouette's lower hull that lies under the centre of mass of
    ``meshes`` (uniform density), with ``supports`` the parts that touch. For a furled
    umbrella that is its tip and the widest part of the canopy."""
    com = trimesh.util.concatenate(list(meshes)).center_mass
    xz = np.vstack([np.asarray(m.vertices)[:, [0, 2]] for m in supports])
    h = ConvexHull(xz)
    for (i, j), eq in zip(h.simplices, h.equations):
        if eq[1] >= 0:  # not on the lower side
            continue
        (x0, z0), (x1, z1) = sorted((tuple(xz[i]), tuple(xz[j])))
        if x0 <= com[0] <= x1:
            return float(np.arctan2(z1 - z0, x1 - x0))
    return 0.0


def rotated_parts(parts: Sequence[ObjectPart], angle: float, axis: Sequence[float]) -> list[ObjectPart]:
    """``parts`` rotated together about ``axis`` through the origin (an object laid on its back)."""
    return [ObjectPart(q.name, rotated(q.mesh, angle, axis), q.rgba, q.collision) for q in parts]


def settled(parts: Sequence[ObjectPart]) -> list[ObjectPart]:
    """``parts`` tilted about y onto the edge they would rest on (see :func:`settle_pitch`)."""
    pitch = settle_pitch([q.mesh for q in parts], [q.mesh for q in parts if q.collision])
    return rotated_parts(parts, pitch, (0.0, 1.0, 0.0))
