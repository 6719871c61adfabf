"""Settable joint commands for the robot: one trajectory per joint group, read by the PD drivers.

The station's controllers track a desired state per robot model instance. Instead of a fixed
trajectory source, :class:`RobotCommandSource` holds one ``PiecewisePolynomial`` per *group*
(base x-y-yaw, head tilt, the seven arm joints, the gripper width) in its abstract state, so an
agent loop (the executor) can replace a group's trajectory between ``AdvanceTo`` calls without
rebuilding the diagram; setting the state through the context invalidates every cached value
that depends on it. Before a trajectory starts and after it ends the group holds the nearest
end value with zero velocity. Scenarios without a goal play their joint knots back through the
same system.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from systems.robot import MAX_GRIPPER_WIDTH, RobotHandles

GROUPS: dict[str, int] = {"base": 3, "head": 1, "arm": 7, "gripper": 1}


@dataclass(frozen=True)
class GroupCommand:
    """A group's trajectory and its derivative (precomputed once, when set)."""

    trajectory: PiecewisePolynomial
    derivative: PiecewisePolynomial

    @staticmethod
    def of(trajectory: PiecewisePolynomial) -> "GroupCommand":
        return GroupCommand(trajectory, trajectory.derivative(1))

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        start, end = self.trajectory.start_time(), self.trajectory.end_time()
        q = self.trajectory.value(min(max(t, start), end)).ravel()
        if start < t < end:
            return q, self.derivative.value(t).ravel()
        return q, np.zeros_like(q)


def hold(value: np.ndarray | list[float] | float) -> PiecewisePolynomial:
    """A constant trajectory: the group stays at ``value``."""
    return PiecewisePolynomial(np.atleast_1d(np.asarray(value, dtype=float)).reshape(-1, 1))


def shifted(trajectory: PiecewisePolynomial, start_time: float) -> PiecewisePolynomial:
    """A copy of ``trajectory`` that starts at ``start_time`` (planners time from zero)."""
    result = trajectory.Clone()
    result.shiftRight(start_time - trajectory.start_time())
    return result


def ramp(start: np.ndarray | float, goal: np.ndarray | float, t0: float,
         duration: float) -> PiecewisePolynomial:
    """A smooth rest-to-rest move (cubic, zero end velocities) from ``start`` to ``goal``."""
    a = np.atleast_1d(np.asarray(start, dtype=float))
    b = np.atleast_1d(np.asarray(goal, dtype=float))
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [t0, t0 + max(duration, 1e-3)], np.column_stack([a, b]), np.zeros(len(a)),
        np.zeros(len(a)))


class RobotCommandSource(LeafSystem):
    """Desired state [q; v] per robot instance, from the groups' current trajectories."""

    def __init__(self, handles: RobotHandles, initial: dict[str, PiecewisePolynomial]):
        super().__init__()
        self._handles = handles
        groups = {name: GroupCommand.of(initial[name]) for name in self._groups()}
        for name, command in groups.items():
            if command.trajectory.rows() != GROUPS[name]:
                raise ValueError(f"group {name!r} needs {GROUPS[name]} rows, "
                                 f"got {command.trajectory.rows()}")
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(groups))
        self.ports = {}
        for instance in handles.instances:
            size = len(handles.joint_names(instance))
            is_base = instance == handles.base
            port = self.DeclareVectorOutputPort(
                f"{'base' if is_base else 'arm'}_desired_state", BasicVector(2 * size),
                lambda context, output, is_base=is_base: output.SetFromVector(
                    self._desired(context, is_base)),
                prerequisites_of_calc={self.time_ticket(), self.all_state_ticket()},
            )
            self.ports[instance] = port

    def _groups(self) -> tuple[str, ...]:
        return ("base", "head", "arm", "gripper") if self._handles.base is not None else (
            "arm", "gripper")

    def _desired(self, context: Context, is_base: bool) -> np.ndarray:
        groups = context.get_abstract_state(self._state_index).get_value()
        t = context.get_time()
        if is_base:
            (qb, vb), (qh, vh) = groups["base"].evaluate(t), groups["head"].evaluate(t)
            return np.concatenate([qb, qh, vb, vh])
        qa, va = groups["arm"].evaluate(t)
        width, rate = groups["gripper"].evaluate(t)
        half = float(np.clip(width[0], 0.0, MAX_GRIPPER_WIDTH)) / 2
        return np.concatenate([qa, [half, half], va, [rate[0] / 2, rate[0] / 2]])

    # ----------------------------------------------------------------- agent-side API
    def current(self, context: Context, group: str) -> PiecewisePolynomial:
        """The trajectory a group follows now (``context`` is this system's context)."""
        return context.get_abstract_state(self._state_index).get_value()[group].trajectory

    def commanded(self, context: Context, group: str, t: float | None = None) -> np.ndarray:
        """The group's commanded position at ``t`` (default: the context's time)."""
        groups = context.get_abstract_state(self._state_index).get_value()
        return groups[group].evaluate(context.get_time() if t is None else t)[0]

    def set(self, context: Context, **trajectories: PiecewisePolynomial) -> None:
        """Replace the trajectories of the named groups (base=..., arm=..., ...)."""
        groups = dict(context.get_abstract_state(self._state_index).get_value())
        for name, trajectory in trajectories.items():
            if name not in groups:
                raise KeyError(f"unknown command group {name!r} (known: {', '.join(groups)})")
            if trajectory.rows() != GROUPS[name]:
                raise ValueError(f"group {name!r} needs {GROUPS[name]} rows, "
                                 f"got {trajectory.rows()}")
            groups[name] = GroupCommand.of(trajectory)
        context.get_mutable_abstract_state(self._state_index).set_value(groups)
