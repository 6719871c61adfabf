"""Export of a procedural :class:`~perception.objects.ObjectSpec` as a Drake SDFormat model.

Each object becomes one folder in a cache outside the repository (``$AFX_CACHE_DIR/objects``,
default ``~/.cache/afx/objects``), keyed by a hash of (category, variant, seed,
generator_version): one OBJ with vertex normals per part (visuals, with the part's colour),
one convex-hull OBJ per colliding part (``drake:declare_convex``), a single link ``body``
whose inertia comes from the combined mesh scaled to the object's mass, and Drake friction
properties. Folders are written under a temporary name and renamed into place, so two
processes generating the same object never see a half-written model.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError

from perception.objects import ObjectSpec

# Bumped when the files written here change, so old cache folders are not reused.
SDF_WRITER_VERSION = 3
MODEL_FILE = "model.sdf"
_SMOOTH_ANGLE_RAD = np.deg2rad(30.0)
# Small spheres under the resting face so that point contact has a support polygon.
SUPPORT_RADIUS = 0.001
SUPPORT_COUNT = 8
# Largest to smallest principal moment of inertia at most (see conditioned_inertia).
MAX_INERTIA_RATIO = 8.0


def default_cache_dir() -> Path:
    """``$AFX_CACHE_DIR`` if set, else ``~/.cache/afx``."""
    env = os.environ.get("AFX_CACHE_DIR")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "afx"


def safe_identifier(name: str) -> str:
    """``name`` reduced to ``[A-Za-z0-9_]`` and not starting with a digit (Drake / SDF safe)."""
    out = re.sub(r"[^A-Za-z0-9_]", "_", name) or "object"
    return out if not out[0].isdigit() else f"obj_{out}"


def cache_key(spec: ObjectSpec) -> str:
    """Hex digest identifying the object's files: what generated it and how it was written."""
    payload = json.dumps(
        {
            "category": spec.category,
            "variant": int(spec.variant),
            "seed": int(spec.seed),
            "generator_version": int(spec.generator_version),
            "sdf_writer_version": SDF_WRITER_VERSION,
        },
        sort_keys=True,
    )
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def object_sdf_path(spec: ObjectSpec, cache_dir: Path | None = None) -> Path:
    """Path of the object's SDFormat file, writing it (once) if the cache does not hold it.

    ``cache_dir`` is the cache root (the model goes into its ``objects/`` subfolder); it
    defaults to :func:`default_cache_dir`. The SDF model is named like ``mug_v0_s12``; add
    it with ``Parser.AddModels`` and rename, or enable ``Parser.SetAutoRenaming(True)``, to
    place several copies.
    """
    root = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
    objects_dir = root.resolve() / "objects"
    model_name = safe_identifier(spec.name)
    final = objects_dir / f"{model_name}_{cache_key(spec)}"
    sdf = final / MODEL_FILE
    if sdf.is_file():
        return sdf

    objects_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=objects_dir))
    try:
        _write_model(spec, model_name, tmp)
        tmp.chmod(0o755)  # mkdtemp makes it private; the cache may be shared
        try:
            os.rename(tmp, final)
        except OSError:
            if not sdf.is_file():
                # A folder without a model (an interrupted manual copy): replace it once.
                shutil.rmtree(final, ignore_errors=True)
                os.rename(tmp, final)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return sdf


def export_obj(mesh: trimesh.Trimesh, path: Path, smooth: bool = True) -> None:
    # Split vertices along sharp edges so flat faces keep flat normals; Drake's OBJ loader
    # requires vertex normals.
    out = trimesh.graph.smooth_shade(mesh, angle=_SMOOTH_ANGLE_RAD) if smooth else mesh
    out.export(str(path), file_type="obj", include_normals=True)


def _inertial(spec: ObjectSpec) -> tuple[np.ndarray, np.ndarray]:
    """(centre of mass, 3x3 inertia about it) for the object's mass, uniform density, its
    smallest principal moments raised by :func:`conditioned_inertia`."""
    mass = float(spec.mass_kg)
    combined = spec.combined_mesh()
    if combined.is_volume and combined.volume > 0:
        scale = mass / float(combined.volume)
        return (np.asarray(combined.center_mass, dtype=float),
                conditioned_inertia(np.asarray(combined.moment_inertia) * scale))
    # Not a closed volume: a solid box of the bounding extents.
    lo, hi = combined.bounds
    x, y, z = hi - lo
    inertia = mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
    return (lo + hi) / 2.0, conditioned_inertia(inertia)


def conditioned_inertia(inertia: np.ndarray, ratio: float = MAX_INERTIA_RATIO) -> np.ndarray:
    """``inertia`` with every principal moment at least the largest / ``ratio``.

    The discrete solver takes the gyroscopic torque explicitly; a long thin object (an
    88 cm umbrella: moments 140 : 1) knocked into a spin at tens of rad/s gains angular
    velocity about its long axis each 10 ms step until the state is no longer finite. A
    thicker axis costs nothing visible in a grasp, a carry or a fall."""
    moments, axes = np.linalg.eigh(0.5 * (inertia + inertia.T))
    floor = float(moments.max()) / ratio
    return (axes * np.maximum(moments, floor)) @ axes.T


def _support_points(spec: ObjectSpec, count: int = SUPPORT_COUNT) -> np.ndarray:
    colliding = [p.mesh for p in spec.parts if p.collision] or [p.mesh for p in spec.parts]
    return support_points(np.vstack([m.vertices for m in colliding]), count)


def support_points(verts: np.ndarray, count: int = SUPPORT_COUNT) -> np.ndarray:
    """Points spread along the outline of the resting face (z = min) of the colliding
    vertices ``verts``, pulled in by the pad radius.

    Point contact gives one contact per geometry pair, so a flat-bottomed hull alone rocks
    on a single point forever; small spheres there give a support polygon that lets the
    object come to rest, as rubber feet do.
    """
    z0 = float(verts[:, 2].min())
    xy = np.unique(np.round(verts[verts[:, 2] <= z0 + 5e-4, :2], 7), axis=0)
    center = xy.mean(axis=0)
    try:
        outline = xy[ConvexHull(xy).vertices]
    except (QhullError, ValueError):  # collinear (a round pen): the two ends of the line
        axis = np.linalg.svd(xy - center)[2][0]
        t = (xy - center) @ axis
        outline = np.array([xy[np.argmin(t)], xy[np.argmax(t)]])
    closed = np.vstack([outline, outline[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    total = float(seg.sum())
    if total < 4 * SUPPORT_RADIUS:
        return np.array([[center[0], center[1], z0]])
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    points = []
    for s in np.arange(count) * total / count:
        i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
        a = (s - cum[i]) / seg[i] if seg[i] > 0 else 0.0
        q = closed[i] + a * (closed[i + 1] - closed[i])
        d = center - q
        n = np.linalg.norm(d)
        if n > 0:
            q = q + d / n * min(SUPPORT_RADIUS, 0.5 * n)
        points.append((q[0], q[1], z0))
    return np.asarray(points)


def _f(x: float) -> str:
    x = float(x)
    return "0" if abs(x) < 1e-12 else f"{x:.9g}"


def _part_file_stems(spec: ObjectSpec) -> list[str]:
    """Unique, safe file stems of the parts' visual meshes, in part order."""
    stems: list[str] = []
    for i, part in enumerate(spec.parts):
        name = safe_identifier(part.name)
        stems.append(f"{name}_{i}" if name in stems else name)
    return stems


def visual_part_files(spec: ObjectSpec, cache_dir: Path | None = None) -> list[tuple[Path, tuple]]:
    """(OBJ path, RGBA) of every part, from the same cache the SDF models use.

    For rendering-only uses (the dataset renderer) that need the run's exact visuals
    without the cost of parsing collision geometry.
    """
    folder = object_sdf_path(spec, cache_dir).parent
    return [(folder / f"{stem}.obj", tuple(part.rgba))
            for stem, part in zip(_part_file_stems(spec), spec.parts)]


def _write_model(spec: ObjectSpec, model_name: str, folder: Path) -> None:
    visuals, collisions = [], []
    mu = _f(spec.friction)
    for name, part in zip(_part_file_stems(spec), spec.parts):
        export_obj(part.mesh, folder / f"{name}.obj")
        rgba = " ".join(_f(c) for c in part.rgba)
        visuals.append(
            f"""      <visual name="{name}_visual">
        <geometry><mesh><uri>{escape(name)}.obj</uri></mesh></geometry>
        <material><diffuse>{rgba}</diffuse></material>
      </visual>"""
        )
        if part.collision:
            collisions.append((name, part.mesh.convex_hull))
    if not collisions:
        collisions.append(("hull", spec.combined_mesh().convex_hull))
    collision_xml = []
    for name, hull in collisions:
        export_obj(hull, folder / f"{name}_hull.obj", smooth=False)
        collision_xml.append(convex_collision_xml(f"{name}_collision", f"{name}_hull.obj", mu))
    collision_xml += support_xml(_support_points(spec), mu)
    com, inertia = _inertial(spec)
    comment = (f"Generated by systems.object_assets from perception.objects: "
               f"{escape(spec.category)} variant {spec.variant},\n     seed {spec.seed}, "
               f"generator_version {spec.generator_version}. Do not edit; it is a cache.")
    body = "\n".join(visuals) + "\n" + "\n".join(collision_xml)
    (folder / MODEL_FILE).write_text(
        sdf_document(comment, model_name, spec.mass_kg, com, inertia, body))


def _proximity_xml(mu: str, rigid_hydroelastic: bool = False) -> str:
    hydro = "\n          <drake:rigid_hydroelastic/>" if rigid_hydroelastic else ""
    return f"""        <drake:proximity_properties>
          <drake:mu_dynamic>{mu}</drake:mu_dynamic>
          <drake:mu_static>{mu}</drake:mu_static>{hydro}
        </drake:proximity_properties>"""


def convex_collision_xml(name: str, uri: str, mu: str) -> str:
    """A ``<collision>`` of a convex OBJ (``drake:declare_convex``) with friction ``mu``."""
    return f"""      <collision name="{name}">
        <geometry><mesh><uri>{escape(uri)}</uri><drake:declare_convex/></mesh></geometry>
{_proximity_xml(mu, rigid_hydroelastic=True)}
      </collision>"""


def support_xml(points: np.ndarray, mu: str) -> list[str]:
    """The small support spheres of :func:`support_points` as ``<collision>`` elements."""
    return [
        f"""      <collision name="support_{k}">
        <pose>{_f(x)} {_f(y)} {_f(z + SUPPORT_RADIUS)} 0 0 0</pose>
        <geometry><sphere><radius>{_f(SUPPORT_RADIUS)}</radius></sphere></geometry>
{_proximity_xml(mu)}
      </collision>"""
        for k, (x, y, z) in enumerate(points)
    ]


def sdf_document(comment: str, model_name: str, mass: float, com: np.ndarray,
                 inertia: np.ndarray, body_xml: str) -> str:
    """A one-link (``body``) SDFormat model with the given inertial and link elements."""
    return f"""<?xml version="1.0"?>
<!-- {comment} -->
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="{model_name}">
    <link name="body">
      <inertial>
        <pose>{_f(com[0])} {_f(com[1])} {_f(com[2])} 0 0 0</pose>
        <mass>{_f(mass)}</mass>
        <inertia>
          <ixx>{_f(inertia[0, 0])}</ixx><ixy>{_f(inertia[0, 1])}</ixy><ixz>{_f(inertia[0, 2])}</ixz>
          <iyy>{_f(inertia[1, 1])}</iyy><iyz>{_f(inertia[1, 2])}</iyz><izz>{_f(inertia[2, 2])}</izz>
        </inertia>
      </inertial>
{body_xml}
    </link>
  </model>
</sdf>
"""
