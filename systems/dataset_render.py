"""Rendering of dataset scenes through the same Drake render path that runs use.

One diagram holds a room, a few furniture pieces and a *pool* of library objects (several
instances per category). A scene moves the objects it needs onto one surface, parks the
rest out of sight, and renders colour and label images from a randomised camera with
``QueryObject.Render*Image`` -- no physics and no diagram rebuild per image, which is what
makes tens of images per second possible on two cores. The pool is rebuilt with new
variants and colours every ``pool_refresh`` scenes.

Lower layers get plain data back: the RGB image, the label image and, per placed object,
its instance id, category and visible mask.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    LightParameter,
    MakeRenderEngineVtk,
    Mesh,
    RenderCameraCore,
    RenderEngineVtkParams,
    Rgba,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo

from perception.objects import category_info, generate_object, num_variants
from systems.furniture import FURNITURE_KINDS, FurniturePiece, Surface, build_piece, rotated_half_extents
from systems.scenario import FurnitureConfig, RoomConfig
from systems.object_assets import visual_part_files
from systems.user_assets import UserObjectSpec, user_visual_files
from systems.station import add_furniture, add_room

APPEARANCE_SEEDS = 64  # colour / jitter seeds per (category, variant)
PARK_XYZ = (50.0, 50.0, -5.0)  # where unused pool objects wait, far outside every view
EDGE = 0.02
GAP = 0.01


@dataclass
class DatasetRenderConfig:
    """Image size, camera and pool settings of the dataset renderer."""

    width: int = 320
    height: int = 240
    fov_y_deg: float = 55.0
    instances_per_category: int = 3
    pool_refresh: int = 200  # scenes between pool rebuilds (new variants, colours)
    lighting_variants: int = 3
    camera_distance: tuple[float, float] = (0.75, 1.5)  # metres from the look-at point
    camera_elevation_deg: tuple[float, float] = (25.0, 65.0)
    camera_azimuth_deg: float = 70.0  # +- around the surface's front
    min_visible_pixels: int = 30
    cache_dir: str = ""  # object mesh cache; empty = AFX_CACHE_DIR or ~/.cache/afx
    # Category -> user object specs (systems.user_assets) that pool instances may be, each
    # instance with probability user_object_share.
    user_objects: dict = field(default_factory=dict)
    user_object_share: float = 0.5


@dataclass
class ObjectRequest:
    """An object a scene needs: its category; the renderer picks a free pool instance."""

    category: str
    role: str = "target"  # "target" or "distractor"; carried through for annotations


@dataclass
class SceneObject:
    """A placed, rendered object with its visible mask (empty if fully hidden)."""

    category: str
    variant: int
    seed: int
    held_out: bool
    role: str
    label_id: int
    mask: np.ndarray
    xyz: tuple[float, float, float]
    yaw: float

    @property
    def visible_pixels(self) -> int:
        return int(self.mask.sum())


@dataclass
class RenderedScene:
    """One rendered image with the objects placed in it."""

    rgb: np.ndarray
    label: np.ndarray
    depth: np.ndarray | None
    objects: list[SceneObject] = field(default_factory=list)
    surface: str = ""
    lighting: int = 0
    X_WC: np.ndarray | None = None  # 4x4 camera optical-frame pose


def _room_furniture(rng: np.random.Generator) -> list[FurnitureConfig]:
    """A varied set of pieces laid out on a 3 x 3 grid of a big room, one per kind."""
    kinds = ["table", "desk", "coffee_table", "counter", "side_table", "shelf"]
    configs = []
    for i, kind in enumerate(kinds):
        length, depth, height = FURNITURE_KINDS[kind].size
        scale = rng.uniform(0.85, 1.15, size=2)
        color = list(np.clip(np.array(FURNITURE_KINDS[kind].color[:3]) * rng.uniform(0.6, 1.3, 3), 0, 1))
        x = -4.0 + 4.0 * (i % 3)
        y = -3.0 + 6.0 * (i // 3)
        configs.append(FurnitureConfig(
            name=f"{kind}", kind=kind, xy=[x, y], yaw_deg=float(rng.uniform(-20, 20)),
            size=[length * scale[0], depth * scale[1], height * float(rng.uniform(0.95, 1.05))],
            color=color + [1.0],
        ))
    return configs


def _lighting(rng: np.random.Generator) -> RenderEngineVtkParams:
    params = RenderEngineVtkParams()
    direction = [float(rng.uniform(-0.6, 0.6)), float(rng.uniform(-0.6, 0.6)), -1.0]
    warm = rng.uniform(0.85, 1.0, 3)
    params.lights = [
        LightParameter(type="directional", frame="camera", intensity=float(rng.uniform(0.3, 0.6)),
                       direction=[0.0, 0.0, 1.0]),
        LightParameter(type="directional", frame="world", intensity=float(rng.uniform(0.4, 0.8)),
                       direction=direction, color=Rgba(*warm, 1.0)),
    ]
    return params


class DatasetSceneRenderer:
    """Renders scenes from a pool of objects; call :meth:`render` once per image."""

    def __init__(self, config: DatasetRenderConfig, categories: list[str], *,
                 held_out_variants: bool, seed: int):
        self.config = config
        self.categories = list(categories)
        self.held_out_variants = held_out_variants
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        self._build()

    # ------------------------------------------------------------------ building
    def _variants(self, category: str) -> list[int]:
        held = set(category_info(category).held_out_variants)
        every = list(range(num_variants(category)))
        if self.held_out_variants:
            return every
        return [v for v in every if v not in held]

    def _build(self) -> None:
        config, rng = self.config, self._rng
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
        add_room(plant, RoomConfig(size=[12.0, 10.0]))
        self.pieces: list[FurniturePiece] = [build_piece(c) for c in _room_furniture(rng)]
        self.furniture_labels: dict[int, str] = {}
        for piece in self.pieces:
            self.furniture_labels[add_furniture(plant, piece)] = piece.name
        cache = Path(config.cache_dir) if config.cache_dir else None
        self.pool: dict[str, list[dict]] = {}
        for category in self.categories:
            variants = self._variants(category)
            entries = []
            for k in range(config.instances_per_category):
                variant = int(variants[int(rng.integers(len(variants)))])
                # Appearance seeds come from a finite set so the mesh cache fills up and
                # later pools load instead of exporting meshes again.
                spec = generate_object(category, variant, int(rng.integers(0, APPEARANCE_SEEDS)))
                users = config.user_objects.get(category, ())
                if users and rng.random() < config.user_object_share:
                    spec = users[int(rng.integers(len(users)))]
                body = self._add_visual_object(plant, spec, f"{category}_{k}", cache)
                # Size queries on trimesh meshes are slow: ask once per pool object.
                entries.append({"spec": spec, "body": body, "extents": np.asarray(spec.extents),
                                "radius": float(spec.footprint_radius)})
            self.pool[category] = entries
        plant.Finalize()
        self.renderers = []
        for i in range(max(1, config.lighting_variants)):
            name = f"dataset_light{i}"
            scene_graph.AddRenderer(name, MakeRenderEngineVtk(_lighting(rng)))
            self.renderers.append(name)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant = plant
        self.scene_graph = scene_graph
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.sg_context = scene_graph.GetMyContextFromRoot(self.context)
        self.world_frame_id = scene_graph.world_frame_id()
        self._scenes_since_build = 0
        self._placed_bodies: list = []
        for entries in self.pool.values():
            for entry in entries:
                self._park(entry["body"])

    @staticmethod
    def _add_visual_object(plant, spec, name: str, cache: Path | None):
        """A free body with the object's visuals only: nothing here collides or falls."""
        instance = plant.AddModelInstance(name)
        body = plant.AddRigidBody("body", instance, SpatialInertia.SolidSphereWithMass(0.1, 0.05))
        files = (user_visual_files(spec, cache) if isinstance(spec, UserObjectSpec)
                 else visual_part_files(spec, cache))
        for i, (path, rgba) in enumerate(files):
            plant.RegisterVisualGeometry(body, RigidTransform(), Mesh(str(path)), f"part{i}",
                                         np.asarray(rgba, dtype=float))
        return body

    def _cameras(self, renderer: str) -> tuple[ColorRenderCamera, DepthRenderCamera]:
        c = self.config
        info = CameraInfo(c.width, c.height, math.radians(c.fov_y_deg))
        core = RenderCameraCore(renderer, info, ClippingRange(0.05, 20.0), RigidTransform())
        return ColorRenderCamera(core, False), DepthRenderCamera(core, DepthRange(0.06, 15.0))

    def _park(self, body) -> None:
        self.plant.SetFreeBodyPose(self.plant_context, body, RigidTransform(list(PARK_XYZ)))

    # ------------------------------------------------------------------ scenes
    def _place(self, surface: Surface, entries: list[dict],
               rng: np.random.Generator) -> list | None:
        """Non-overlapping (xy, yaw) on the surface for every pool entry, or None.

        The largest footprints go first, when the surface is still empty.
        """
        area = 4.0 * surface.half_size[0] * surface.half_size[1]
        if sum(math.pi * e["radius"] ** 2 for e in entries) > 1.2 * area:
            return None  # far more footprint than surface: don't try 60 positions each
        circles: list[tuple[float, float, float]] = []
        poses: list = [None] * len(entries)
        for i in sorted(range(len(entries)), key=lambda i: -entries[i]["radius"]):
            extents, r = entries[i]["extents"], entries[i]["radius"]
            if extents[2] >= surface.clearance:
                return None
            for _ in range(60):
                yaw = float(rng.uniform(-math.pi, math.pi))
                hx, hy = rotated_half_extents(extents, yaw)
                fx, fy = surface.half_size[0] - hx - EDGE, surface.half_size[1] - hy - EDGE
                if fx <= 0 or fy <= 0:
                    continue
                xy = (float(rng.uniform(-fx, fx)), float(rng.uniform(-fy, fy)))
                if all(math.hypot(xy[0] - cx, xy[1] - cy) >= r + cr + GAP for cx, cy, cr in circles):
                    circles.append((xy[0], xy[1], r))
                    poses[i] = (xy, yaw)
                    break
            else:
                return None
        return poses

    def _camera_pose(self, target: np.ndarray, surface: Surface,
                     rng: np.random.Generator) -> RigidTransform:
        c = self.config
        distance = rng.uniform(*c.camera_distance)
        elevation = math.radians(rng.uniform(*c.camera_elevation_deg))
        azimuth = surface.yaw - math.pi / 2 + math.radians(rng.uniform(-c.camera_azimuth_deg,
                                                                       c.camera_azimuth_deg))
        eye = target + distance * np.array([math.cos(elevation) * math.cos(azimuth),
                                            math.cos(elevation) * math.sin(azimuth),
                                            math.sin(elevation)])
        forward = (target - eye) / np.linalg.norm(target - eye)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        R = RotationMatrix(np.column_stack([right, down, forward]))
        roll = RotationMatrix(RollPitchYaw(0.0, 0.0, math.radians(rng.uniform(-5, 5))))
        return RigidTransform(R @ roll, eye)

    def render(self, requests: list[ObjectRequest], rng: np.random.Generator, *,
               with_depth: bool = False) -> RenderedScene | None:
        """Place the requested objects on a random surface and render; None if they don't fit."""
        if self._scenes_since_build >= self.config.pool_refresh:
            self._build()
        counts: dict[str, int] = {}
        chosen = []
        for request in requests:
            k = counts.get(request.category, 0)
            if k >= len(self.pool[request.category]):
                raise ValueError(f"a scene asks for more than {k} {request.category} instances")
            counts[request.category] = k + 1
            chosen.append((request, self.pool[request.category][k]))
        surfaces = [s for piece in self.pieces for s in piece.surfaces
                    if math.isinf(s.clearance) or s.clearance > 0.2]
        order = rng.permutation(len(surfaces))
        poses = None
        for index in order:
            surface = surfaces[int(index)]
            poses = self._place(surface, [entry for _, entry in chosen], rng)
            if poses is not None:
                break
        if poses is None:
            return None
        for body in self._placed_bodies:  # the previous scene's objects go back to the park
            self._park(body)
        self._placed_bodies = [entry["body"] for _, entry in chosen]
        placed = []
        for (request, entry), (xy, yaw) in zip(chosen, poses):
            x, y = surface.to_world(xy)
            X = RigidTransform(RollPitchYaw(0.0, 0.0, surface.yaw + yaw), [x, y, surface.center[2] + 1e-4])
            self.plant.SetFreeBodyPose(self.plant_context, entry["body"], X)
            placed.append((request, entry, (x, y, surface.center[2]), surface.yaw + yaw))
        if placed:
            target = np.mean([p[2] for p in placed], axis=0) + [0.0, 0.0, 0.05]
        else:
            target = np.array(surface.center) + [0.0, 0.0, 0.05]
        X_WC = self._camera_pose(np.asarray(target), surface, rng)
        lighting = int(rng.integers(len(self.renderers)))
        color_camera, depth_camera = self._cameras(self.renderers[lighting])
        query = self.scene_graph.get_query_output_port().Eval(self.sg_context)
        rgb = np.array(query.RenderColorImage(color_camera, self.world_frame_id, X_WC).data)[..., :3]
        label = np.array(query.RenderLabelImage(color_camera, self.world_frame_id, X_WC).data)[..., 0]
        depth = None
        if with_depth:
            depth = np.array(query.RenderDepthImage(depth_camera, self.world_frame_id, X_WC).data)[..., 0]
        objects = []
        for request, entry, xyz, yaw in placed:
            label_id = int(entry["body"].index())
            spec = entry["spec"]
            objects.append(SceneObject(spec.category, spec.variant, spec.seed, spec.held_out,
                                       request.role, label_id, label == label_id, xyz, yaw))
        self._scenes_since_build += 1
        return RenderedScene(rgb, label, depth, objects, surface.furniture, lighting,
                             X_WC.GetAsMatrix4())
