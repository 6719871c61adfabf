"""Inverse kinematics of the arm for a tool pose, collision-free in the planning scene.

Drake's ``InverseKinematics`` with position and orientation constraints on ``gripper_tcp``
and a posture cost. Plain solves from a few seeds are cheap (a few ms) and usually land in
free space; when every one of them collides, the solve is repeated with a minimum-distance
constraint evaluated through the scene's collision checker, so it honours the same
paddings, the held object and the grasp-time filters as the path planner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    InverseKinematics,
    MinimumDistanceLowerBoundConstraint,
)
from pydrake.solvers import SnoptSolver, Solve

from planning.failures import PlanningFailure
from planning.robot_model import ARM_READY_POSTURE
from planning.scene import PlanningScene


@dataclass(frozen=True)
class IkConfig:
    """Tolerances and effort of one IK request."""

    # Tight: the pads go within millimetres of table tops and objects at a grasp.
    position_tolerance: float = 0.0005  # m, per axis
    angle_tolerance: float = 0.005  # rad
    plain_seeds: int = 3  # seeds tried without the collision constraint
    collision_seeds: int = 2  # seeds tried with it, when all plain solutions collide
    posture_weight: float = 0.1
    collision_iterations: int = 60  # SNOPT major iterations with the collision constraint
    time_limit: float = 0.25  # s per solve


def solve_ik(scene: PlanningScene, X_WG: RigidTransform, width: float,
             q_seed: np.ndarray | None = None, config: IkConfig = IkConfig(),
             rng: np.random.Generator | None = None) -> np.ndarray | PlanningFailure:
    """Plant positions placing the tool frame at ``X_WG`` with the fingers at ``width``.

    Collision-free in the scene's current mode (target ignored or not, object held or
    not). Returns a PlanningFailure("unreachable") when no seed gives a valid solution.
    """
    rng = rng or np.random.default_rng(0)
    seeds = _seeds(scene, q_seed, config.plain_seeds + config.collision_seeds, rng)
    found_any = False
    for k, seed in enumerate(seeds):
        with_collision = k >= config.plain_seeds
        q = _solve_once(scene, X_WG, width, seed, config, with_collision)
        if q is None:
            continue
        found_any = True
        if scene.config_free(q):
            return q
    if found_any:
        return PlanningFailure("unreachable", "every IK solution for the pose is in collision")
    p = X_WG.translation()
    return PlanningFailure("unreachable",
                           f"no IK solution for the tool at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f})")


def _seeds(scene: PlanningScene, q_seed: np.ndarray | None, count: int,
           rng: np.random.Generator) -> list[np.ndarray]:
    lo, hi = scene.limits.lower, scene.limits.upper
    seeds = []
    if q_seed is not None:
        seeds.append(np.asarray(q_seed, dtype=float))
    seeds.append(ARM_READY_POSTURE.copy())
    while len(seeds) < count:
        centre = seeds[0] if q_seed is not None else ARM_READY_POSTURE
        spread = 0.5 * (hi - lo) * 0.6
        seeds.append(np.clip(centre + rng.uniform(-1, 1, 7) * spread, lo, hi))
    return seeds[:count]


def _solve_once(scene: PlanningScene, X_WG: RigidTransform, width: float, seed: np.ndarray,
                config: IkConfig, with_collision: bool) -> np.ndarray | None:
    plant = scene.plant
    _, plant_context = scene.plant_context_for_ik()
    ik = InverseKinematics(plant, plant_context, with_joint_limits=True)
    p = X_WG.translation()
    tol = config.position_tolerance
    ik.AddPositionConstraint(scene.tcp_frame, [0.0, 0.0, 0.0], plant.world_frame(),
                             p - tol, p + tol)
    ik.AddOrientationConstraint(scene.tcp_frame, RotationMatrix(), plant.world_frame(),
                                X_WG.rotation(), config.angle_tolerance)
    q = ik.q()
    finger = scene.full_q(np.zeros(7), width)[scene.finger_indices]
    prog = ik.prog()
    prog.AddBoundingBoxConstraint(finger, finger, q[scene.finger_indices])
    nominal = scene.full_q(seed, width)
    weights = np.zeros(scene.num_positions)
    weights[scene.arm_indices] = config.posture_weight
    prog.AddQuadraticErrorCost(np.diag(weights), nominal, q)
    if with_collision:
        context = scene.checker_context()
        prog.AddConstraint(
            MinimumDistanceLowerBoundConstraint(scene.checker, 0.0, context, None, 0.02), q)
    solver = SnoptSolver()
    if solver.available():
        # An unreachable pose makes SNOPT iterate for seconds; a reachable one converges in
        # tens of major iterations.
        prog.SetSolverOption(solver.solver_id(), "Major iterations limit",
                             config.collision_iterations if with_collision else 200)
        prog.SetSolverOption(solver.solver_id(), "Time limit", config.time_limit)
        result = solver.Solve(prog, nominal)
    else:
        result = Solve(prog, nominal)
    if not result.is_success():
        return None
    return np.asarray(result.GetSolution(q))


def translated(X: RigidTransform, offset_W: np.ndarray) -> RigidTransform:
    """A pose moved by a world-frame offset (pregrasp, lift, place poses)."""
    return RigidTransform(X.rotation(), X.translation() + np.asarray(offset_W, dtype=float))
