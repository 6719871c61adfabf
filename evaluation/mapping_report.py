"""The run directory of a mapping tour: metrics.json, the map and grid exports, and plots.

Trajectory errors compare each estimate (wheel odometry, KISS-ICP alone, the fused pose
graph after the last optimisation, and the fused pose as it was known online) with the base
pose the simulator had when each frame was captured. The occupancy grid is scored against
the grid rasterised from the room's walls, furniture and objects (systems.mapping).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from perception.mapping import occupancy_iou, trajectory_metrics, write_ply
from perception.mapping.trajectory import path_length
from systems.mapping import MappingTour, true_footprints
from systems.run_directory import RunDirectory
from systems.scenario import dump_scenario

ESTIMATES = (("wheel_odometry", "wheel"), ("kiss_icp", "kiss"), ("fused", "fused"),
             ("fused_online", "fused_online"))
COLORS = {"truth": "black", "wheel_odometry": "tab:orange", "kiss_icp": "tab:blue",
          "fused": "tab:green"}
# Targets of issue 6, measured with `afx map scenarios/mapping_tour.yaml`.
TARGETS = {"fused_ate_rmse_m": 0.02, "fused_drift_percent": 0.5, "ate_ratio_wheel_to_fused": 3.0,
           "mapping_frames_per_s": 10.0, "occupancy_iou": 0.9}


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def mapping_metrics(tour: MappingTour) -> dict:
    """All the numbers of a tour, as metrics.json holds them."""
    mapper = tour.mapper
    metrics: dict = {"status": tour.status, "error": tour.error, "frames": len(mapper.frames),
                     "collision_frames": tour.collision_frames}
    if not mapper.frames:
        return metrics
    traj = mapper.trajectories()
    truth = np.array(tour.truth[: len(mapper.frames)])
    per = {name: trajectory_metrics(traj[key], truth) for name, key in ESTIMATES
           if np.all(np.isfinite(traj[key]))}
    metrics["path_length_m"] = path_length(truth)
    metrics["trajectories"] = per
    metrics["ate_rmse_m"] = {name: m["ate_rmse_m"] for name, m in per.items()}
    metrics["rpe"] = {name: m["rpe"] for name, m in per.items()}
    metrics["drift_percent"] = {name: m["drift_percent"] for name, m in per.items()}
    constraints = mapper.graph.constraints
    loops = [c for c in constraints if c.kind == "loop"]
    metrics["graph"] = {
        "keyframes": len(mapper.graph),
        "loop_closures": len(loops),
        "loop_closures_inlier": sum(mapper.graph.inlier(c) for c in loops),
        "submap_matches": sum(c.kind == "match" for c in constraints),
        "match_attempts": mapper.loops.attempts,
    }
    if tour.true_grid is not None:
        grid = mapper.occupancy(tour.system.occupancy_bounds)
        metrics["occupancy"] = {**occupancy_iou(grid, tour.true_grid),
                                "resolution_m": grid.resolution, "cells": int(grid.occupied.size)}
        metrics["occupancy_iou"] = metrics["occupancy"]["iou_mean"]
        if tour.true_grid_majority is not None:
            metrics["occupancy_majority_rule"] = occupancy_iou(grid, tour.true_grid_majority)
    timing = mapper.timings.summary()
    sensors = tour.system.sensor_timings
    timing["depth_noise_ms_per_frame"] = 1e3 * sensors.depth_noise_s / max(1, sensors.frames)
    timing.update(sim_time_s=tour.sim_time_s, wall_time_s=tour.wall_time_s,
                  build_time_s=tour.build_time_s,
                  real_time_factor=tour.sim_time_s / tour.wall_time_s if tour.wall_time_s else None,
                  render_ms=tour.render_ms)
    metrics["timing"] = timing
    metrics["mapping_frames_per_s"] = timing["mapping_frames_per_s"]
    fused, wheel = per.get("fused"), per.get("wheel_odometry")
    if fused and wheel:
        ratio = wheel["ate_rmse_m"] / fused["ate_rmse_m"] if fused["ate_rmse_m"] > 0 else math.inf
        values = {"fused_ate_rmse_m": fused["ate_rmse_m"],
                  "fused_drift_percent": fused["drift_percent"],
                  "ate_ratio_wheel_to_fused": ratio,
                  "mapping_frames_per_s": timing["mapping_frames_per_s"],
                  "occupancy_iou": metrics.get("occupancy_iou", math.nan)}
        lower_is_better = {"fused_ate_rmse_m", "fused_drift_percent"}
        metrics["targets"] = {
            name: {"value": values[name], "target": target,
                   "met": bool(values[name] <= target if name in lower_is_better
                               else values[name] >= target)}
            for name, target in TARGETS.items()}
    return _finite(metrics)


def _room_outline(ax, tour: MappingTour) -> None:
    from matplotlib.patches import Polygon

    scenario = tour.scenario
    sx, sy = scenario.room.size
    ax.plot([-sx / 2, sx / 2, sx / 2, -sx / 2, -sx / 2], [-sy / 2, -sy / 2, sy / 2, sy / 2, -sy / 2],
            color="0.3", lw=1.5)
    heights = tuple(scenario.mapping.obstacle_heights)
    for fp in true_footprints(scenario, tour.layout, heights)[4:]:  # [4:]: not the walls
        c, s = math.cos(fp.yaw), math.sin(fp.yaw)
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * fp.half_size
        xy = corners @ np.array([[c, s], [-s, c]]) + fp.center
        ax.add_patch(Polygon(xy, closed=True, color="0.85", zorder=0))


def plot_trajectories(path: Path, tour: MappingTour) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    traj = tour.mapper.trajectories()
    truth = np.array(tour.truth[: len(traj["time"])])
    fig, ax = plt.subplots(figsize=(8, 7))
    _room_outline(ax, tour)
    ax.plot(truth[:, 0], truth[:, 1], color=COLORS["truth"], lw=2.5, label="ground truth")
    for name, key in ESTIMATES[:3]:
        if np.all(np.isfinite(traj[key])):
            ate = np.sqrt(np.mean(np.sum((traj[key][:, :2] - truth[:, :2]) ** 2, axis=1)))
            ax.plot(traj[key][:, 0], traj[key][:, 1], color=COLORS[name], lw=1.2,
                    label=f"{name.replace('_', ' ')} (ATE {100 * ate:.1f} cm)")
    poses = tour.mapper.keyframe_poses()
    for c in tour.mapper.graph.constraints:
        if c.kind == "loop" and tour.mapper.graph.inlier(c):
            ax.plot(poses[[c.i, c.j], 0], poses[[c.i, c.j], 1], color="tab:red", lw=0.6, alpha=0.5)
    ax.plot([], [], color="tab:red", lw=0.6, label="loop closures")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Base trajectory, top view")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_occupancy(path: Path, tour: MappingTour) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid = tour.mapper.occupancy(tour.system.occupancy_bounds)
    truth = tour.true_grid
    x0, y0 = grid.origin
    extent = (x0, x0 + grid.shape[1] * grid.resolution, y0, y0 + grid.shape[0] * grid.resolution)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5))
    axes[0].imshow(grid.to_image(), extent=extent)
    axes[0].set_title("Mapped occupancy (black occupied, white free, grey unknown)")
    if truth is not None:
        diff = np.full(grid.shape + (3,), 255, np.uint8)
        diff[grid.occupied & truth.occupied] = (0, 0, 0)
        diff[grid.occupied & ~truth.occupied] = (220, 40, 40)
        diff[~grid.occupied & truth.occupied] = (40, 90, 230)
        diff[~grid.known & ~truth.occupied] = (160, 160, 160)
        axes[1].imshow(diff[::-1], extent=extent)
        iou = occupancy_iou(grid, truth)
        axes[1].set_title(f"Against the true layout: red false obstacle, blue missed, "
                          f"grey unknown\nIoU occupied {iou['iou_occupied']:.3f}, free "
                          f"{iou['iou_free']:.3f}, mean {iou['iou_mean']:.3f}", fontsize=9)
    for ax in axes:
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_cloud(path: Path, tour: MappingTour, max_points: int = 40000) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cloud = tour.mapper.map_cloud()
    rng = np.random.default_rng(0)
    keep = rng.permutation(len(cloud))[:max_points]
    points = cloud.points[keep]
    colors = (cloud.colors[keep] / 255.0) if cloud.colors is not None else "0.4"
    fig = plt.figure(figsize=(13, 6))
    top = fig.add_subplot(1, 2, 1)
    order = np.argsort(points[:, 2])
    top.scatter(points[order, 0], points[order, 1], s=1, c=colors[order] if cloud.colors is not None else colors)
    top.set_aspect("equal")
    top.set_title(f"Map, top view ({len(cloud)} voxels of {tour.mapper.config.voxel_size * 100:.0f} cm)")
    side = fig.add_subplot(1, 2, 2, projection="3d")
    side.scatter(points[:, 0], points[:, 1], points[:, 2], s=0.5, c=colors)
    side.view_init(elev=35, azim=-60)
    side.set_box_aspect((np.ptp(points[:, 0]), np.ptp(points[:, 1]), max(0.5, np.ptp(points[:, 2]))))
    side.set_title("Map, oblique view")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_mapping_run(out_dir: Path, tour: MappingTour, source: str = "<scenario>") -> dict:
    """Write the run directory of a tour; returns its metrics."""
    from PIL import Image

    run = RunDirectory(out_dir)
    try:
        run.write_text("scenario.yaml", dump_scenario(tour.scenario))
        run.event("mapping_tour", source=source, status=tour.status, error=tour.error,
                  frames=len(tour.mapper.frames))
        metrics = mapping_metrics(tour)
        if tour.mapper.frames:
            traj = tour.mapper.trajectories()
            np.savez(run.root / "trajectories.npz", truth=np.array(tour.truth[: len(traj["time"])]),
                     keyframes=tour.mapper.keyframe_poses(), **traj)
            write_ply(run.root / "map.ply", tour.mapper.map_cloud())
            grid = tour.mapper.occupancy(tour.system.occupancy_bounds)
            Image.fromarray(grid.to_image()).save(run.root / "occupancy.png")
            np.savez(run.root / "occupancy.npz", origin=np.array(grid.origin),
                     resolution=grid.resolution, occupied=grid.occupied, known=grid.known)
            plot_trajectories(run.images / "trajectories.png", tour)
            plot_occupancy(run.images / "occupancy.png", tour)
            plot_cloud(run.images / "map_render.png", tour)
        run.write_json("metrics.json", metrics)
        run.event("end", status=tour.status)
    finally:
        run.close()
    return metrics
