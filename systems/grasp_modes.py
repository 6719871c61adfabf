"""The ``attach`` grasp mode: fix the object to the gripper once the closed gripper is near it.

The paper's trials attach the grasped object to the gripper with a fixed joint. Drake 1.51
fixes a weld constraint's frames when it is added (before ``Finalize()``), so a weld cannot
be aimed at an object and a relative pose chosen at run time. Distance constraints can: their
bodies, points and length live in the context (``SetDistanceConstraintParams``) and can be
switched on and off (``SetConstraintActiveStatus``). Six rigid distance constraints between
three points on the palm and three points on the object, paired like the legs of a Stewart
platform, remove all six relative degrees of freedom: a weld at whatever pose the object is
held. The pool of six is added once, between the palm and any object, inactive; attaching
re-aims it at the grasped object. SAP (the station's solver) is required.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import DistanceConstraintParams, MultibodyPlant
from pydrake.multibody.tree import MultibodyConstraintId, RigidBody
from pydrake.systems.framework import Context

PALM_BODY = "gripper_palm"
# Three points on the palm (its frame) and, for the object, the same triangle turned by 60
# degrees and moved 6 cm along the palm's z: legs (a0,b0) (a0,b1) (a1,b1) (a1,b2) (a2,b2)
# (a2,b0) make a rigid hexapod.
_TRIANGLE = 0.04
_LEG_OFFSET = 0.06
_LEGS = ((0, 0), (0, 1), (1, 1), (1, 2), (2, 2), (2, 0))


def _triangle(radius: float, phase: float, z: float) -> np.ndarray:
    angles = phase + np.array([0.0, 2.0, 4.0]) * np.pi / 3
    return np.column_stack([radius * np.cos(angles), radius * np.sin(angles), np.full(3, z)])


@dataclass
class Attachment:
    """The six constraint ids and the palm body they pull on; at most one object at a time."""

    palm: RigidBody
    ids: tuple[MultibodyConstraintId, ...]
    attached: str = ""


def add_attachment(plant: MultibodyPlant, palm: RigidBody, anchor: RigidBody) -> Attachment:
    """Add the (inactive) constraint pool before ``Finalize()``; ``anchor`` is any free body."""
    a = _triangle(_TRIANGLE, 0.0, 0.0)
    b = _triangle(_TRIANGLE, np.pi / 3, _LEG_OFFSET)
    ids = tuple(plant.AddDistanceConstraint(palm, a[i], anchor, b[j],
                                            float(np.linalg.norm(a[i] - b[j])))
                for i, j in _LEGS)
    return Attachment(palm, ids)


def deactivate_all(plant: MultibodyPlant, context: Context, attachment: Attachment) -> None:
    """Switch the pool off (a new context has it on, as added)."""
    for cid in attachment.ids:
        plant.SetConstraintActiveStatus(context, cid, False)
    attachment.attached = ""


def attach(plant: MultibodyPlant, context: Context, attachment: Attachment, body: RigidBody,
           name: str) -> None:
    """Fix ``body`` to the palm at the relative pose they have in ``context`` now."""
    X_WA = attachment.palm.EvalPoseInWorld(context)
    X_WB = body.EvalPoseInWorld(context)
    a = _triangle(_TRIANGLE, 0.0, 0.0)
    b_A = _triangle(_TRIANGLE, np.pi / 3, _LEG_OFFSET)
    X_BA = X_WB.inverse() @ X_WA
    b = np.array([X_BA @ p for p in b_A])  # the same points, in the object's frame
    for cid, (i, j) in zip(attachment.ids, _LEGS):
        length = float(np.linalg.norm(a[i] - b_A[j]))
        params = DistanceConstraintParams(attachment.palm.index(), a[i], body.index(), b[j],
                                          length, np.inf, 0.0)
        plant.SetDistanceConstraintParams(context, cid, params)
        plant.SetConstraintActiveStatus(context, cid, True)
    attachment.attached = name


def release(plant: MultibodyPlant, context: Context, attachment: Attachment) -> None:
    deactivate_all(plant, context, attachment)
