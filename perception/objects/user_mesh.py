"""A user's mesh file (OBJ, STL, PLY, glTF/GLB) made into a simulator-ready object.

The procedural library builds objects that are closed, z-up, in metres and resting on z = 0;
a scanned or downloaded mesh is none of these for sure. :func:`load_user_mesh` reads the file
and brings it to the library's conventions: units and up axis converted, scaled, repaired
until it is a closed volume (so it has a mass distribution), turned onto a stable resting
face and centred like a library object. :func:`convex_decomposition` gives the collision
geometry (approximate convex decomposition with CoACD, one convex hull as the fallback) and
:func:`mass_properties` the inertia at the given mass or density. Everything here is plain
numpy / trimesh; caching and the Drake model live in ``systems.user_assets``.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from perception.objects.spec import RGBA, ObjectPart, ObjectSpec

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".gltf", ".glb")
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
UP_AXES = ("z", "y")
# auto: keep the authored orientation when it rests stably, else the most likely stable
# pose; stable: always the most likely stable pose; authored: as authored, never turned.
REST_MODES = ("auto", "stable", "authored")
COLLISION_MODES = ("coacd", "hull")
DEFAULT_DENSITY = 1000.0  # kg/m^3 when neither a mass nor a density is given
DEFAULT_COLOR: RGBA = (0.7, 0.7, 0.7, 1.0)
# Vertices this close above the lowest point form the support polygon of the authored pose.
SUPPORT_TOLERANCE = 0.002
# The centre of mass must lie this far inside the support polygon for a pose to count as
# stable (a small push does not tip it).
STABILITY_MARGIN = 0.003


class UserMeshError(ValueError):
    """A mesh that cannot be used; the message is one line and names no field (the caller
    adds the scenario field and the file)."""


@dataclass(frozen=True)
class MeshImport:
    """How to read a user mesh: units, up axis, scale, size limits and the resting pose."""

    scale: float = 1.0
    units: str = "m"
    up_axis: str = "z"
    rest: str = "auto"
    # Largest side after scaling must lie in [min_size, max_size] metres.
    min_size: float = 0.01
    max_size: float = 2.0


@dataclass(eq=False)
class UserMesh:
    """A repaired mesh in the object frame (z up, bottom centre at the origin)."""

    mesh: trimesh.Trimesh
    color: RGBA
    file_hash: str  # sha256 of the file's bytes (first 16 hex digits)
    repairs: tuple[str, ...]  # what repair changed, for the run's log
    rest: str  # how the resting pose was chosen
    # 4x4 from file coordinates to the object frame (units, up axis, scale, rest, centring).
    transform: np.ndarray = field(default_factory=lambda: np.eye(4))


@dataclass(frozen=True)
class DecompositionConfig:
    """CoACD settings; chosen so a mug-sized mesh decomposes in seconds on two cores."""

    method: str = "coacd"  # or "hull": one convex hull, no decomposition
    threshold: float = 0.1  # CoACD's concavity threshold (smaller: more, tighter pieces)
    max_hulls: int = 8
    resolution: int = 500
    mcts_iterations: int = 20
    mcts_depth: int = 2
    mcts_nodes: int = 10
    seed: int = 0


@dataclass(eq=False)
class UserObjectSpec(ObjectSpec):
    """An :class:`ObjectSpec` whose single part is a user's mesh; placement, rendering and
    the dataset treat it like a library object."""

    source: str = ""
    file_hash: str = ""
    options: MeshImport = field(default_factory=MeshImport)
    repairs: tuple[str, ...] = ()
    rest: str = ""
    collision_method: str = "coacd"  # see COLLISION_MODES

    @property
    def name(self) -> str:
        return f"{self.category}_user_{self.file_hash[:8]}"


def file_digest(path: Path) -> str:
    """sha256 of a file's bytes, first 16 hex digits: the cache key of everything derived."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()[:16]


def check_options(options: MeshImport) -> None:
    """UserMeshError for an option outside its range (before any file is read)."""
    if options.units not in UNITS:
        raise UserMeshError(f"units must be one of {', '.join(UNITS)}, got {options.units!r}")
    if options.up_axis not in UP_AXES:
        raise UserMeshError(f"up_axis must be z or y, got {options.up_axis!r}")
    if options.rest not in REST_MODES:
        raise UserMeshError(f"rest must be one of {', '.join(REST_MODES)}, got {options.rest!r}")
    if not (math.isfinite(options.scale) and options.scale > 0):
        raise UserMeshError(f"scale must be a positive number, got {options.scale!r}")


def _read(path: Path) -> trimesh.Trimesh:
    if not path.is_file():
        raise UserMeshError("no such mesh file")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise UserMeshError(f"unsupported mesh format {path.suffix!r} (use {', '.join(MESH_SUFFIXES)})")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=True)
    except Exception as error:  # trimesh raises many types for broken files
        raise UserMeshError(f"cannot read the mesh: {type(error).__name__}: {error}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise UserMeshError("the mesh file holds no triangles")
    if not np.all(np.isfinite(loaded.vertices)):
        raise UserMeshError("the mesh has non-finite vertex coordinates")
    return loaded


def _color(mesh: trimesh.Trimesh) -> RGBA:
    """The mesh's own main colour (vertex / face colours or its material), if it has one."""
    try:
        visual = mesh.visual
        if visual.kind == "texture":
            rgba = np.asarray(visual.material.main_color, dtype=float)
        elif visual.kind in ("face", "vertex"):
            rgba = np.asarray(visual.main_color, dtype=float)
        else:
            return DEFAULT_COLOR
    except (AttributeError, ValueError):
        return DEFAULT_COLOR
    return tuple(float(c) for c in np.clip(rgba / 255.0, 0.0, 1.0))  # type: ignore[return-value]


def _fill_boundary_loops(mesh: trimesh.Trimesh) -> int:
    """Close every open boundary loop with a fan around its centroid; returns the count.

    trimesh's own ``fill_holes`` closes only triangles and quads; the open end of a swept
    handle is a ring of a dozen edges.
    """
    edges = mesh.edges_sorted
    open_edges = trimesh.grouping.group_rows(edges, require_count=1)
    if len(open_edges) == 0:
        return 0
    # Directed boundary edges as the faces wind them; walking them traces each loop.
    directed = mesh.edges[open_edges]
    following = {int(a): int(b) for a, b in directed}
    if len(following) != len(directed):  # a vertex where two holes touch: not a simple loop
        return 0
    vertices = list(mesh.vertices)
    faces = list(mesh.faces)
    loops = 0
    seen: set[int] = set()
    for start in list(following):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        nxt = following.get(start)
        while nxt is not None and nxt != start and nxt not in seen:
            loop.append(nxt)
            seen.add(nxt)
            nxt = following.get(nxt)
        if nxt != start or len(loop) < 3:
            continue
        centre = len(vertices)
        vertices.append(mesh.vertices[loop].mean(axis=0))
        # The hole's faces run against the boundary's direction so the winding stays consistent.
        for a, b in zip(loop, loop[1:] + loop[:1]):
            faces.append([b, a, centre])
        loops += 1
    if loops:
        mesh.vertices = np.asarray(vertices)
        mesh.faces = np.asarray(faces)
    return loops


def repair_mesh(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, tuple[str, ...]]:
    """A closed, consistently outward-wound copy of ``mesh``, or UserMeshError.

    Steps: merge duplicate vertices, drop degenerate and duplicate faces, close holes,
    fix winding and normals per connected part. A mesh still open or non-manifold after
    that is beyond repair: it has no inside, so no volume or inertia.
    """
    # Geometry only: texture seams and split normals must not keep the surface apart.
    mesh = trimesh.Trimesh(np.asarray(mesh.vertices), np.asarray(mesh.faces), process=False)
    repairs: list[str] = []
    before = len(mesh.faces)
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        raise UserMeshError("the mesh has only degenerate triangles")
    if len(mesh.faces) < before:
        repairs.append(f"removed {before - len(mesh.faces)} degenerate or duplicate faces")
    if not mesh.is_watertight:
        count = len(mesh.faces)
        trimesh.repair.fill_holes(mesh)
        loops = _fill_boundary_loops(mesh)
        if len(mesh.faces) > count:
            repairs.append(f"closed holes ({len(mesh.faces) - count} faces added, {loops} loops)")
    trimesh.repair.fix_normals(mesh, multibody=True)
    if not mesh.is_watertight:
        _, multiplicity = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
        open_edges = int(np.sum(multiplicity == 1))
        shared = int(np.sum(multiplicity > 2))
        raise UserMeshError(
            f"not a closed surface after repair ({open_edges} open edges, {shared} edges "
            f"shared by more than two faces): close it in a mesh editor"
        )
    if not mesh.is_winding_consistent or mesh.volume <= 0:
        raise UserMeshError("the surface's inside and outside cannot be told apart after repair")
    return mesh, tuple(repairs)


def _axes_transform(options: MeshImport) -> np.ndarray:
    """Units, scale and up axis: file coordinates to a z-up frame in metres."""
    T = np.eye(4)
    if options.up_axis == "y":  # y up, z towards the viewer (glTF): x stays, y -> z, z -> -y
        T[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
    S = np.diag([UNITS[options.units] * options.scale] * 3 + [1.0])
    return T @ S


def _support_stable(mesh: trimesh.Trimesh) -> bool:
    """Whether the centre of mass lies inside the support polygon of the lowest vertices."""
    hull = mesh.convex_hull
    z0 = float(hull.vertices[:, 2].min())
    support = hull.vertices[hull.vertices[:, 2] <= z0 + SUPPORT_TOLERANCE, :2]
    if len(support) < 3:
        return False
    com = np.asarray(mesh.center_mass[:2])
    try:
        from scipy.spatial import ConvexHull, QhullError

        polygon = ConvexHull(support)
    except (QhullError, ValueError):
        return False
    # Each hull facet: normal . x + offset <= 0 inside; the margin keeps it off the edge.
    distances = polygon.equations[:, :2] @ com + polygon.equations[:, 2]
    return bool(np.all(distances <= -STABILITY_MARGIN))


def _rest_transform(mesh: trimesh.Trimesh, mode: str) -> tuple[np.ndarray, str]:
    if mode == "authored":
        return np.eye(4), "authored"
    if mode == "auto" and _support_stable(mesh):
        return np.eye(4), "authored (stable)"
    transforms, probabilities = trimesh.poses.compute_stable_poses(mesh, n_samples=1)
    if len(transforms) == 0:
        if mode == "auto":
            return np.eye(4), "authored (no stable pose found)"
        raise UserMeshError("no stable resting pose found (rest: stable)")
    k = int(np.argmax(probabilities))
    return np.asarray(transforms[k]), f"stable pose {k} (probability {probabilities[k]:.2f})"


def _align_footprint(mesh: trimesh.Trimesh) -> np.ndarray:
    """A turn about z that puts the footprint's smallest bounding rectangle on the axes,
    its long side along x (the library's convention), so placement boxes stay tight."""
    from scipy.spatial import ConvexHull, QhullError

    xy = np.asarray(mesh.convex_hull.vertices)[:, :2]
    try:
        outline = xy[ConvexHull(xy).vertices]
    except (QhullError, ValueError):
        return np.eye(4)
    edges = np.diff(np.vstack([outline, outline[:1]]), axis=0)
    best, best_area = 0.0, math.inf
    for angle in np.arctan2(edges[:, 1], edges[:, 0]):
        c, s = math.cos(-angle), math.sin(-angle)
        turned = xy @ np.array([[c, s], [-s, c]])
        size = np.ptp(turned, axis=0)
        area = float(size[0] * size[1])
        if area < best_area - 1e-12:
            best, best_area = -angle + (math.pi / 2 if size[1] > size[0] else 0.0), area
    return trimesh.transformations.rotation_matrix(best, [0, 0, 1])


def _centre(mesh: trimesh.Trimesh) -> np.ndarray:
    lo, hi = mesh.bounds
    T = np.eye(4)
    T[:3, 3] = [-(lo[0] + hi[0]) / 2.0, -(lo[1] + hi[1]) / 2.0, -lo[2]]
    return T


def load_user_mesh(path: str | Path, options: MeshImport = MeshImport()) -> UserMesh:
    """Read, convert, check the size of, repair and rest a mesh file; UserMeshError if unusable."""
    check_options(options)
    path = Path(path)
    raw = _read(path)
    color = _color(raw)
    digest = file_digest(path)
    axes = _axes_transform(options)
    mesh = raw.copy()
    mesh.apply_transform(axes)
    size = float(np.max(mesh.extents))
    if not options.min_size <= size <= options.max_size:
        hint = ""
        if size > options.max_size and options.units == "m":
            hint = " (authored in millimetres or centimetres? set units: mm or cm)"
        raise UserMeshError(
            f"{size:.3g} m across after scaling, outside {options.min_size:g} .. "
            f"{options.max_size:g} m{hint}"
        )
    mesh, repairs = repair_mesh(mesh)
    rest, how = _rest_transform(mesh, options.rest)
    if how.startswith("stable pose"):  # a computed pose's yaw is arbitrary: align it
        rest = _align_footprint(mesh.copy().apply_transform(rest)) @ rest
    mesh.apply_transform(rest)
    centre = _centre(mesh)
    mesh.apply_transform(centre)
    return UserMesh(mesh=mesh, color=color, file_hash=digest, repairs=repairs, rest=how,
                    transform=centre @ rest @ axes)


def mass_properties(mesh: trimesh.Trimesh, mass: float = 0.0,
                    density: float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, centre of mass, 3x3 inertia about it) of the closed mesh at uniform density.

    ``mass`` wins when given, else ``density`` (kg/m^3), else :data:`DEFAULT_DENSITY`.
    """
    volume = float(mesh.volume)
    if volume <= 0:
        raise UserMeshError("the mesh encloses no volume")
    if mass <= 0:
        mass = (density if density > 0 else DEFAULT_DENSITY) * volume
    inertia = np.asarray(mesh.moment_inertia, dtype=float) * (mass / volume)
    return float(mass), np.asarray(mesh.center_mass, dtype=float), inertia


def convex_decomposition(mesh: trimesh.Trimesh,
                         config: DecompositionConfig = DecompositionConfig()
                         ) -> tuple[list[trimesh.Trimesh], str]:
    """Convex pieces covering the mesh and the method that made them ("coacd" or "hull").

    CoACD splits a concave object (a mug: walls, bottom, handle) into pieces whose hulls
    follow its shape, so a gripper can reach into the handle and a cup holds its cavity
    free. Where CoACD is unavailable or fails, one convex hull of the whole mesh is used.
    """
    if config.method == "coacd":
        try:
            import coacd
        except ImportError:
            return [mesh.convex_hull], "hull (coacd is not installed)"
        coacd.set_log_level("error")
        try:
            pieces = coacd.run_coacd(
                coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
                threshold=config.threshold, max_convex_hull=config.max_hulls,
                preprocess_mode="off",  # the mesh is already closed and manifold
                resolution=config.resolution, mcts_iterations=config.mcts_iterations,
                mcts_max_depth=config.mcts_depth, mcts_nodes=config.mcts_nodes,
                seed=config.seed,
            )
        except Exception as error:  # a native failure on an odd mesh: fall back
            return [mesh.convex_hull], f"hull (coacd failed: {error})"
        hulls = []
        for vertices, faces in pieces:
            piece = trimesh.Trimesh(np.asarray(vertices), np.asarray(faces), process=True)
            if len(piece.vertices) >= 4:
                hull = piece.convex_hull
                if hull.volume > 1e-12:
                    hulls.append(hull)
        if hulls:
            return hulls, "coacd"
        return [mesh.convex_hull], "hull (coacd returned no pieces)"
    if config.method == "hull":
        return [mesh.convex_hull], "hull"
    raise UserMeshError(f"collision must be one of {', '.join(COLLISION_MODES)}, got {config.method!r}")


def user_object_spec(path: str | Path, category: str, options: MeshImport = MeshImport(), *,
                     mass: float = 0.0, density: float = 0.0, friction: float = 0.6,
                     color: RGBA | None = None) -> UserObjectSpec:
    """A user mesh as an :class:`ObjectSpec` (one part) at the given mass or density."""
    loaded = load_user_mesh(path, options)
    total, _, _ = mass_properties(loaded.mesh, mass, density)
    part = ObjectPart("body", loaded.mesh, tuple(color) if color else loaded.color, True)
    return UserObjectSpec(
        category=category, variant=-1, seed=0, held_out=False, parts=[part],
        mass_kg=round(total, 6), friction=float(friction), source=str(Path(path).resolve()),
        file_hash=loaded.file_hash, options=options, repairs=loaded.repairs, rest=loaded.rest,
    )
