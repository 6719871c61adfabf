"""Shared boolean-free shape helpers that each return one closed, outward-wound mesh.

Everything is built from revolved profiles, capped tubes, extruded star-shaped polygons and
convex hulls, so no boolean engine (manifold3d) is needed and every result is watertight by
construction; :func:`solid` checks that and fixes the winding sign.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh
from trimesh.creation import revolve as _revolve


def solid(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Return ``mesh`` with outward normals; raise if it is not a closed, consistent surface."""
    if not (mesh.is_watertight and mesh.is_winding_consistent):
        raise ValueError("generated mesh is not a closed, consistently wound surface")
    if mesh.volume < 0:
        mesh.invert()
    if not mesh.volume > 0:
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
    radius: float,
    radius_b: float | None = None,
    sections: int = 12,
    binormal_hint: Sequence[float] = (0.0, 1.0, 0.0),
) -> trimesh.Trimesh:
    """A capped tube swept along a polyline (a mug handle, a lamp arm).

    The cross-section is an ellipse with semi-axes ``radius`` (in the path's bending plane)
    and ``radius_b`` (along ``binormal_hint``, which must never be parallel to the path).
    """
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        raise ValueError("a tube needs at least two path points")
    rb = radius if radius_b is None else radius_b
    tangents = np.gradient(path, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    hint = np.asarray(binormal_hint, dtype=float)
    binormals = hint - tangents * (tangents @ hint)[:, None]
    binormals /= np.linalg.norm(binormals, axis=1, keepdims=True)
    normals = np.cross(binormals, tangents)
    phi = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    ca, sb = radius * np.cos(phi), rb * np.sin(phi)
    rings = path[:, None, :] + ca[None, :, None] * normals[:, None, :] + sb[None, :, None] * binormals[:, None, :]
    n, k = len(path), sections
    verts = np.vstack([rings.reshape(-1, 3), path[0], path[-1]])
    start, end = n * k, n * k + 1
    faces = []
    for i in range(n - 1):
        for j in range(k):
            a, b = i * k + j, i * k + (j + 1) % k
            c, d = a + k, b + k
            faces += [(a, b, d), (a, d, c)]
    for j in range(k):
        faces.append((start, (j + 1) % k, j))
        faces.append((end, (n - 1) * k + j, (n - 1) * k + (j + 1) % k))
    return solid(trimesh.Trimesh(verts, np.asarray(faces), process=False))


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
