"""Shared fixtures: one object-mesh cache per test session, kept out of the user's home."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent

def _is_sweep(path: Path) -> bool:
    """Sweep files (afx sweep) sit beside the scenarios; they have top-level axes."""
    return any(line.startswith("axes:") for line in path.read_text().splitlines())


SCENARIOS = sorted(p for p in (REPO / "scenarios").glob("*.yaml") if not _is_sweep(p))
SWEEP_FILES = sorted(p for p in (REPO / "scenarios").glob("*.yaml") if _is_sweep(p))


@pytest.fixture(scope="session", autouse=True)
def object_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cache = tmp_path_factory.mktemp("afx_cache")
    previous = os.environ.get("AFX_CACHE_DIR")
    os.environ["AFX_CACHE_DIR"] = str(cache)
    yield cache
    if previous is None:
        os.environ.pop("AFX_CACHE_DIR", None)
    else:
        os.environ["AFX_CACHE_DIR"] = previous


def tool_configuration(station, X_WG, q_seed: np.ndarray, position_tolerance: float = 0.003,
                       angle_tolerance: float = 0.02) -> np.ndarray:
    """Arm joints (Drake's InverseKinematics) putting the station's tool frame at ``X_WG``."""
    from pydrake.math import RotationMatrix
    from pydrake.multibody.inverse_kinematics import InverseKinematics
    from pydrake.solvers import Solve

    plant = station.plant
    context = plant.CreateDefaultContext()
    ik = InverseKinematics(plant, context, with_joint_limits=True)
    tcp = plant.GetFrameByName("gripper_tcp", station.robot.arm)
    ik.AddPositionConstraint(tcp, [0, 0, 0], plant.world_frame(),
                             X_WG.translation() - position_tolerance,
                             X_WG.translation() + position_tolerance)
    ik.AddOrientationConstraint(tcp, RotationMatrix(), plant.world_frame(), X_WG.rotation(),
                                angle_tolerance)
    q0 = plant.GetPositions(context).copy()
    q0[:7] = q_seed
    result = Solve(ik.prog(), q0)
    assert result.is_success(), "IK failed for the test grasp"
    return result.GetSolution(ik.q())[:7]
