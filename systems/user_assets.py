"""User objects and furniture in a scenario: mesh and model files made into Drake models.

A scenario entry with ``mesh:`` goes through ``perception.objects.user_mesh`` (units, up
axis, repair, resting pose, mass) and becomes a :class:`UserObjectSpec`, which placement and
the dataset renderer treat like a library spec. Its convex decomposition and SDFormat model
are written once into ``<cache>/user_assets/``, keyed by the file's content hash and every
option that changes the geometry, so a second run (or a second scenario naming the same
file) loads them instead of decomposing again. An entry with ``model_file:`` (SDFormat or
URDF) is used as written; only its size is measured, for placement.

Bad input raises :class:`ScenarioError` naming the scenario field and the file.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import importlib.util
import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError

from perception.objects import CATEGORIES, ObjectPart, ObjectSpec, category_info
from perception.files import write_text_atomic
from perception.objects.user_mesh import (
    COLLISION_MODES,
    DecompositionConfig,
    MeshImport,
    UserMeshError,
    UserObjectSpec,
    check_options,
    convex_decomposition,
    mass_properties,
    user_object_spec,
)
from systems.errors import ScenarioError
from systems.object_assets import (
    _f,
    convex_collision_xml,
    default_cache_dir,
    export_obj,
    safe_identifier,
    sdf_document,
    support_points,
    support_xml,
)
from systems.scenario import FurnitureConfig, ObjectPlacement, UserAssetFields

# Bumped when the files written here change, so old cache folders are not reused.
USER_ASSET_VERSION = 1
MODEL_SUFFIXES = (".sdf", ".urdf")
OBJECT_MAX_SIZE = 2.0  # metres across, after scaling
FURNITURE_MAX_SIZE = 5.0
DEFAULT_FRICTION = 0.6
CACHE_SUBDIR = "user_assets"


@dataclass(eq=False)
class ModelFileSpec(ObjectSpec):
    """An object from a user's SDFormat / URDF file: its single body's geometry (as convex
    hulls, for placement only), mass and where the body frame sits in the object frame."""

    model_file: str = ""
    body_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def name(self) -> str:
        return f"{self.category}_model"


@dataclass(frozen=True)
class Decomposition:
    """Convex pieces of a user mesh on disk, and how they were made."""

    folder: Path
    hull_files: tuple[str, ...]
    method: str
    seconds: float  # time the decomposition took when it was computed
    cached: bool  # loaded from the cache in this call


# --------------------------------------------------------------------------- paths
def resolve_asset_path(uri: str) -> Path:
    """A file path from a scenario's ``mesh`` / ``model_file`` value.

    ``package://NAME/rest`` names a file of a Drake package (``drake``, ...) or, failing
    that, of an installed Python package (``pybullet_data``); anything else is a path.
    """
    if uri.startswith("package://"):
        name, _, rest = uri[len("package://"):].partition("/")
        from pydrake.multibody.parsing import PackageMap

        packages = PackageMap()
        if packages.Contains(name):
            return Path(packages.GetPath(name)) / rest
        try:
            found = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            found = None
        if found is None or not found.submodule_search_locations:
            raise UserMeshError(f"no Drake package or installed Python package named {name!r}")
        return Path(list(found.submodule_search_locations)[0]) / rest
    if "://" in uri:
        raise UserMeshError(f"unsupported URI scheme in {uri!r} (use a path or package://)")
    return Path(uri).expanduser()


def _field_error(source: str, path: str, uri: str, reason: str) -> ScenarioError:
    return ScenarioError(source, path, f"{uri}: {reason}")


def _check_common(entry: UserAssetFields, source: str, path: str) -> str:
    """The scenario field that names the file ("mesh" or "model_file"); checks the options."""
    if entry.mesh and entry.model_file:
        raise ScenarioError(source, f"{path}.mesh", "give mesh or model_file, not both")
    name = "mesh" if entry.mesh else "model_file"
    uri = entry.mesh or entry.model_file
    if entry.mesh:
        try:
            check_options(MeshImport(scale=entry.scale, units=entry.units, up_axis=entry.up_axis))
        except UserMeshError as error:
            key = str(error).split(" ", 1)[0]
            raise ScenarioError(source, f"{path}.{key}", str(error)) from None
        if entry.collision not in COLLISION_MODES:
            raise ScenarioError(source, f"{path}.collision",
                                f"must be one of {', '.join(COLLISION_MODES)}, got {entry.collision!r}")
    else:
        for key, default in (("scale", 1.0), ("units", "m"), ("up_axis", "z")):
            if getattr(entry, key) != default:
                raise ScenarioError(source, f"{path}.{key}", "applies to mesh files only; "
                                    "set scale and units inside the model file")
        suffix = Path(uri).suffix.lower()
        if suffix not in MODEL_SUFFIXES:
            raise _field_error(source, f"{path}.model_file", uri,
                               f"unsupported model format {suffix!r} (use .sdf or .urdf)")
    try:
        file = resolve_asset_path(uri)
    except UserMeshError as error:
        raise _field_error(source, f"{path}.{name}", uri, str(error)) from None
    if not file.is_file():
        raise _field_error(source, f"{path}.{name}", uri, "no such file")
    return name


def _stamp(file: Path) -> tuple[int, int]:
    info = file.stat()
    return info.st_mtime_ns, info.st_size


# --------------------------------------------------------------------------- objects
def is_user_entry(entry: UserAssetFields) -> bool:
    return bool(entry.mesh or entry.model_file)


@lru_cache(maxsize=64)
def _load_mesh_object(file: str, stamp: tuple[int, int], category: str, options: MeshImport,
                      mass: float, density: float, friction: float,
                      color: tuple[float, ...] | None) -> UserObjectSpec:
    """Mesh processing is deterministic in its inputs (the stamp stands for the content)."""
    del stamp
    return user_object_spec(file, category, options, mass=mass, density=density,
                            friction=friction, color=color)


def object_from_placement(placement: ObjectPlacement, source: str, path: str) -> ObjectSpec:
    """The spec of a user object entry (``objects[i]`` at ``path``); ScenarioError if bad."""
    name = _check_common(placement, source, path)
    uri = placement.mesh or placement.model_file
    if not placement.category:
        raise ScenarioError(source, f"{path}.category",
                            "name the object's category (for the knowledge base and the oracle)")
    if placement.mass < 0 or placement.density < 0:
        raise ScenarioError(source, f"{path}.mass", "mass and density must be >= 0")
    if placement.mass > 0 and placement.density > 0:
        raise ScenarioError(source, f"{path}.density", "give mass or density, not both")
    if placement.friction is not None and not 0.0 < placement.friction <= 2.0:
        raise ScenarioError(source, f"{path}.friction", "must be in (0, 2]")
    if placement.color and (len(placement.color) != 4
                            or not all(0.0 <= c <= 1.0 for c in placement.color)):
        raise ScenarioError(source, f"{path}.color", "must be RGBA in [0, 1]")
    file = resolve_asset_path(uri)
    if name == "model_file":
        for key in ("mass", "density"):
            if getattr(placement, key):
                raise ScenarioError(source, f"{path}.{key}", "applies to mesh files only; a "
                                    "model file carries its own inertia")
        try:
            return _model_object(str(file.resolve()), _stamp(file), placement.category)
        except UserMeshError as error:
            raise _field_error(source, f"{path}.model_file", uri, str(error)) from None
    friction = placement.friction
    if friction is None:
        friction = (category_info(placement.category).friction
                    if placement.category in CATEGORIES else DEFAULT_FRICTION)
    options = MeshImport(scale=placement.scale, units=placement.units,
                         up_axis=placement.up_axis, rest=placement.rest,
                         max_size=OBJECT_MAX_SIZE)
    try:
        check_options(options)
        spec = _load_mesh_object(str(file.resolve()), _stamp(file), placement.category, options,
                                 float(placement.mass), float(placement.density),
                                 float(friction),
                                 tuple(placement.color) if placement.color else None)
    except UserMeshError as error:
        if str(error).startswith("rest "):
            raise ScenarioError(source, f"{path}.rest", str(error)) from None
        raise _field_error(source, f"{path}.mesh", uri, str(error)) from None
    # A copy: the cached spec is shared by every entry naming the same file.
    return dataclasses.replace(spec, collision_method=placement.collision)


def category_warning(category: str, knowledge_base) -> str | None:
    """A warning for a category the knowledge base does not know, naming the tasks the
    object will therefore not serve (those of the nearest known category), else None."""
    known = set(knowledge_base.categories)
    if category in known:
        return None
    close = difflib.get_close_matches(category, sorted(known), n=1, cutoff=0.5)
    if close:
        tasks = [t.name for t in knowledge_base.tasks_served_by(close[0])]
        shown = "; ".join(tasks[:4]) + (f"; and {len(tasks) - 4} more" if len(tasks) > 4 else "")
        return (f"category {category!r} is not in the knowledge base, so the oracle and the "
                f"affordance model will not offer it for any task; the nearest known "
                f"category {close[0]!r} serves: {shown}")
    return (f"category {category!r} is not in the knowledge base, so the oracle and the "
            f"affordance model will not offer it for any of its {len(knowledge_base)} tasks")


# --------------------------------------------------------------------------- cache
def _cache_root(cache_dir: Path | None) -> Path:
    root = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
    return root.resolve() / CACHE_SUBDIR


def _digest(payload: dict) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


def _write_atomically(final: Path, write) -> None:
    """Fill a temporary sibling folder with ``write(folder)`` and rename it to ``final``;
    a concurrent writer of the same folder wins and its result is kept."""
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
    try:
        write(tmp)
        tmp.chmod(0o755)
        try:
            os.rename(tmp, final)
        except OSError:
            if not (final / "meta.json").is_file():
                shutil.rmtree(final, ignore_errors=True)
                os.rename(tmp, final)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def geometry_key(spec: UserObjectSpec) -> str:
    """What the processed mesh depends on: the file's bytes, the import options and this
    writer's version."""
    return _digest({"file": spec.file_hash, "options": dataclasses.asdict(spec.options),
                    "version": USER_ASSET_VERSION})


def geometry_folder(spec: UserObjectSpec, cache_dir: Path | None = None) -> Path:
    """The spec's cache folder holding ``visual.obj`` (with normals), written once."""
    folder = _cache_root(cache_dir) / f"{safe_identifier(spec.category)}_{geometry_key(spec)}"
    if not (folder / "meta.json").is_file():
        def write(tmp: Path) -> None:
            export_obj(spec.parts[0].mesh, tmp / "visual.obj")
            (tmp / "meta.json").write_text(json.dumps(
                {"source": spec.source, "file_hash": spec.file_hash,
                 "options": dataclasses.asdict(spec.options), "repairs": list(spec.repairs),
                 "rest": spec.rest}, indent=1))

        _write_atomically(folder, write)
    return folder


def decompose(spec: UserObjectSpec, config: DecompositionConfig,
              cache_dir: Path | None = None) -> Decomposition:
    """The spec's convex pieces from the cache, computing and storing them the first time
    (in a ``collision_<key>`` folder beside the visual, keyed by CoACD's settings)."""
    key = _digest({"decomposition": dataclasses.asdict(config), "version": USER_ASSET_VERSION})
    folder = geometry_folder(spec, cache_dir) / f"collision_{key}"
    meta_file = folder / "meta.json"
    if meta_file.is_file():
        meta = json.loads(meta_file.read_text())
        return Decomposition(folder, tuple(meta["hulls"]), meta["method"], meta["seconds"], True)
    started = time.perf_counter()
    hulls, method = convex_decomposition(spec.parts[0].mesh, config)
    seconds = time.perf_counter() - started

    def write(tmp: Path) -> None:
        names = [f"hull_{k:02d}.obj" for k in range(len(hulls))]
        for name, hull in zip(names, hulls):
            export_obj(hull, tmp / name, smooth=False)
        (tmp / "meta.json").write_text(json.dumps(
            {"method": method, "seconds": seconds, "hulls": names,
             "config": dataclasses.asdict(config)}, indent=1))

    _write_atomically(folder, write)
    meta = json.loads(meta_file.read_text())
    return Decomposition(folder, tuple(meta["hulls"]), meta["method"], meta["seconds"], False)


def decomposition_config(spec: UserObjectSpec) -> DecompositionConfig:
    return DecompositionConfig(method=spec.collision_method)


def user_model_sdf(spec: UserObjectSpec, cache_dir: Path | None = None) -> Path:
    """Path of the spec's SDFormat model (one link ``body``), written once per collision
    setting and physical parameters beside its cached visual."""
    parts = decompose(spec, decomposition_config(spec), cache_dir)
    part = spec.parts[0]
    physics = _digest({"collision": parts.folder.name, "mass": spec.mass_kg,
                       "friction": spec.friction, "rgba": list(part.rgba)})
    sdf = parts.folder.parent / f"model_{physics}.sdf"
    if sdf.is_file():
        return sdf
    mass, com, inertia = mass_properties(part.mesh, spec.mass_kg)
    mu = _f(spec.friction)
    rgba = " ".join(_f(c) for c in part.rgba)
    visual = f"""      <visual name="visual">
        <geometry><mesh><uri>visual.obj</uri></mesh></geometry>
        <material><diffuse>{rgba}</diffuse></material>
      </visual>"""
    collisions = [convex_collision_xml(f"hull_{k}", f"{parts.folder.name}/{name}", mu)
                  for k, name in enumerate(parts.hull_files)]
    collisions += support_xml(support_points(np.asarray(part.mesh.vertices)), mu)
    comment = (f"Generated by systems.user_assets from {Path(spec.source).name} "
               f"(sha256 {spec.file_hash}), collision {parts.method}. Do not edit; it is a cache.")
    text = sdf_document(comment.replace("--", "- -"), safe_identifier(spec.name), mass, com,
                        inertia, visual + "\n" + "\n".join(collisions))
    return write_text_atomic(sdf, text)


def user_visual_files(spec: UserObjectSpec, cache_dir: Path | None = None) -> list[tuple[Path, tuple]]:
    """(OBJ with normals, RGBA) of the spec's visual, for render-only uses (the dataset);
    no decomposition is run for it."""
    return [(geometry_folder(spec, cache_dir) / "visual.obj", tuple(spec.parts[0].rgba))]


# --------------------------------------------------------------------------- model files
def _shape_points(shape) -> np.ndarray:
    """Points whose convex hull bounds a Drake shape, in the shape's frame."""
    from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, Sphere

    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    if isinstance(shape, Sphere):
        r = shape.radius()
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * r
    if isinstance(shape, Ellipsoid):
        half = np.array([shape.a(), shape.b(), shape.c()])
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    if isinstance(shape, (Cylinder, Capsule)):
        r = shape.radius()
        h = shape.length() / 2 + (r if isinstance(shape, Capsule) else 0.0)
        angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        ring = np.column_stack([r * np.cos(angles), r * np.sin(angles)])
        return np.vstack([np.column_stack([ring, np.full(16, z)]) for z in (-h, h)])
    if isinstance(shape, (Mesh, Convex)):
        hull = shape.GetConvexHull()
        return np.array([hull.vertex(i) for i in range(hull.num_vertices())])
    return np.zeros((0, 3))


def _obj_lacks_normals(path: Path) -> bool:
    """Whether some face of an OBJ file names no vertex normal (Drake's renderer needs them)."""
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return False  # Drake reports the unreadable file itself
    for line in lines:
        if line.startswith("f "):
            for corner in line.split()[1:]:
                fields = corner.split("/")
                if len(fields) < 3 or not fields[2]:
                    return True
    return False


def _check_visual(shape) -> None:
    from pydrake.geometry import Mesh

    if isinstance(shape, Mesh) and shape.extension() == ".obj" and shape.source().is_path():
        path = Path(shape.source().path())
        if _obj_lacks_normals(path):
            raise UserMeshError(f"its mesh {path.name} has faces without vertex normals, which "
                                "Drake's renderer needs: export it with normals, or name the "
                                "mesh with mesh: so they are computed")


def model_geometry(file: Path) -> tuple[list[str], np.ndarray, float]:
    """(body names, hull points of every geometry in the first body's frame at the default
    configuration, total mass) of a model file; UserMeshError if Drake cannot parse it."""
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    try:
        instances = Parser(plant).AddModels(str(file))
    except Exception as error:  # Drake reports parse errors as RuntimeError / SystemExit text
        first = " ".join(str(error).split())[:300]
        raise UserMeshError(f"Drake cannot parse it: {first}") from None
    world = plant.world_body().index()
    for instance in instances:
        for j in plant.GetJointIndices(instance):
            if plant.get_joint(j).parent_body().index() == world:
                raise UserMeshError("the model fixes itself to the world (a joint to link "
                                    "'world'); remove it: the scenario places the model")
    plant.Finalize()
    bodies = [plant.get_body(i) for instance in instances for i in plant.GetBodyIndices(instance)]
    if not bodies:
        raise UserMeshError("the model has no links")
    context = plant.CreateDefaultContext()
    inspector = scene_graph.model_inspector()
    X_WR = plant.EvalBodyPoseInWorld(context, bodies[0])
    points = []
    for body in bodies:
        X_RB = X_WR.inverse() @ plant.EvalBodyPoseInWorld(context, body)
        for geometry in plant.GetCollisionGeometriesForBody(body) or []:
            local = _shape_points(inspector.GetShape(geometry))
            if len(local):
                X_BG = inspector.GetPoseInFrame(geometry)
                points.append((X_RB @ X_BG).multiply(local.T).T)
        frame_id = plant.GetBodyFrameIdIfExists(body.index())
        if frame_id is not None:
            from pydrake.geometry import Role

            for geometry in inspector.GetGeometries(frame_id, Role.kIllustration):
                _check_visual(inspector.GetShape(geometry))
                local = _shape_points(inspector.GetShape(geometry))
                if len(local):
                    points.append((X_RB @ inspector.GetPoseInFrame(geometry)).multiply(local.T).T)
    if not points:
        raise UserMeshError("the model has no geometry")
    mass = float(sum(body.default_mass() for body in bodies))
    return [b.name() for b in bodies], np.vstack(points), mass


@lru_cache(maxsize=64)
def _model_object(file: str, stamp: tuple[int, int], category: str) -> ModelFileSpec:
    del stamp
    names, points, mass = model_geometry(Path(file))
    if len(names) != 1:
        raise UserMeshError(f"an object model must have exactly one link, this one has "
                            f"{len(names)} ({', '.join(names[:5])})")
    size = float(np.max(np.ptp(points, axis=0)))
    if not 0.01 <= size <= OBJECT_MAX_SIZE:
        raise UserMeshError(f"{size:.3g} m across, outside 0.01 .. {OBJECT_MAX_SIZE:g} m")
    lo, hi = points.min(axis=0), points.max(axis=0)
    offset = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
    hull = trimesh.convex.convex_hull(points + offset)
    return ModelFileSpec(
        category=category, variant=-1, seed=0, held_out=False,
        parts=[ObjectPart("body", hull, (0.7, 0.7, 0.7, 1.0), True)], mass_kg=mass,
        friction=DEFAULT_FRICTION, model_file=file, body_offset=tuple(float(v) for v in offset),
    )


# --------------------------------------------------------------------------- furniture
@dataclass(frozen=True)
class UserPieceGeometry:
    """A user furniture piece in its own frame: the model to weld, the boxes planning and
    mapping see (one per convex piece) and its top surface."""

    model_sdf: str
    boxes: tuple[tuple[str, tuple[float, float, float], tuple[float, float, float]], ...]
    size: tuple[float, float, float]
    surface_half_size: tuple[float, float] | None = None


def _hull_boxes(hulls: list[np.ndarray]) -> tuple:
    boxes = []
    for k, vertices in enumerate(hulls):
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        boxes.append((f"piece{k}", tuple(float(v) for v in (lo + hi) / 2),
                      tuple(float(v) for v in np.maximum(hi - lo, 1e-3))))
    return tuple(boxes)


def _surface_extent(points: np.ndarray, height: float) -> tuple[float, float] | None:
    """Half sizes of the rectangle (centred on the piece's origin) inside the outline of
    the geometry's points lying at ``height`` (within 2 cm below it)."""
    near = points[(points[:, 2] >= height - 0.02) & (points[:, 2] <= height + 0.005), :2]
    if len(near) < 3:
        return None
    try:
        outline = near[ConvexHull(near).vertices]
    except (QhullError, ValueError):
        return None
    hx = float(min(abs(outline[:, 0].min()), outline[:, 0].max()))
    hy = float(min(abs(outline[:, 1].min()), outline[:, 1].max()))
    return (hx, hy) if hx > 0.02 and hy > 0.02 else None


def furniture_geometry(config: FurnitureConfig, source: str, path: str,
                       cache_dir: Path | None = None) -> UserPieceGeometry:
    """Resolve a user furniture entry (``room.furniture[i]`` at ``path``)."""
    name = _check_common(config, source, path)
    uri = config.mesh or config.model_file
    if config.size:
        raise ScenarioError(source, f"{path}.size", "does not apply to a user piece; use scale")
    if not (math.isfinite(config.surface_height) and config.surface_height >= 0):
        raise ScenarioError(source, f"{path}.surface_height", "must be >= 0 metres")
    file = resolve_asset_path(uri)
    try:
        if name == "mesh":
            options = MeshImport(scale=config.scale, units=config.units, up_axis=config.up_axis,
                                 rest="authored", max_size=FURNITURE_MAX_SIZE)
            color = tuple(config.color) if config.color else None
            spec = _load_mesh_object(str(file.resolve()), _stamp(file), "furniture", options,
                                     0.0, 0.0, DEFAULT_FRICTION, color)
            spec = dataclasses.replace(spec, collision_method=config.collision)
            sdf = user_model_sdf(spec, cache_dir)
            parts = decompose(spec, decomposition_config(spec), cache_dir)
            hulls = [np.asarray(trimesh.load(str(parts.folder / h), force="mesh").vertices)
                     for h in parts.hull_files]
            points = np.asarray(spec.parts[0].mesh.vertices)
            model = str(sdf)
        else:
            names, points, _ = model_geometry(file)
            hulls = [points]
            model = str(file.resolve())
            lo = points.min(axis=0)
            if lo[2] < -0.01:
                raise UserMeshError(f"the model reaches {-lo[2]:.2f} m below its origin, "
                                    "which stands on the floor")
    except UserMeshError as error:
        raise _field_error(source, f"{path}.{name}", uri, str(error)) from None
    lo, hi = points.min(axis=0), points.max(axis=0)
    size = tuple(float(v) for v in hi - lo)
    surface = None
    if config.surface_height > 0:
        if config.surface_height > hi[2] + 0.005:
            raise ScenarioError(source, f"{path}.surface_height",
                                f"{config.surface_height:g} m is above the piece's top ({hi[2]:.3f} m)")
        surface = _surface_extent(points, config.surface_height)
        if surface is None:
            raise ScenarioError(source, f"{path}.surface_height",
                                f"the piece has no horizontal surface at {config.surface_height:g} m")
    return UserPieceGeometry(model_sdf=model, boxes=_hull_boxes(hulls), size=size,
                             surface_half_size=surface)
