"""A diverged simulation raises a Python error instead of aborting the process."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from systems.robot import GravityCompensation, SimulationDiverged, add_robot


def test_non_finite_state_raises_instead_of_aborting() -> None:
    plant = MultibodyPlant(0.001)
    handles = add_robot(plant, "fixed", RigidTransform())
    plant.Finalize()
    gravity = GravityCompensation(plant, handles)
    context = gravity.CreateDefaultContext()
    port = gravity.get_output_port(0)
    state = np.zeros(plant.num_multibody_states())
    gravity.get_input_port(0).FixValue(context, state)
    assert np.all(np.isfinite(port.Eval(context)))
    state[0] = np.nan
    gravity.get_input_port(0).FixValue(context, state)
    with pytest.raises(SimulationDiverged, match="diverged at t = 0.000 s"):
        port.Eval(context)


def test_a_pen_spun_off_a_desk_slows_down_instead_of_spinning_up() -> None:
    """The case that diverged in build_workspace seed 3: a pen bounced off the desk at
    ~60 rad/s about a transverse axis and, in free flight, the explicit gyroscopic term
    spun it up until the state was no longer finite. With conditioned inertia and the
    free joint's angular damping it slows down."""
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.systems.analysis import Simulator

    from systems import load_scenario
    from systems.layout import resolve_layout
    from systems.station import build_station

    scenario = load_scenario(None, scenario_text=(
        "{objects: [{name: pen, category: pen, variant: 0, seed: 3, surface: floor,"
        " xy: [1.0, 0.0]}], room: {size: [40.0, 40.0]}, robot: {base_xy: [-15.0, 0.0]}}"))
    station = build_station(scenario, resolve_layout(scenario, "spin test"))
    plant = station.plant
    body = station.object_body("pen")
    joint = plant.GetJointByName("body_free", body.model_instance())
    assert joint.default_angular_damping() > 0
    simulator = Simulator(station.diagram)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetFreeBodyPose(context, body, RigidTransform([1.0, 0.0, 30.0]))  # room to fall
    plant.SetFreeBodySpatialVelocity(context, body,
                                     SpatialVelocity([40.0, 20.0, 35.0], [0, 0, 0]))
    simulator.AdvanceTo(1.0)
    spin = plant.EvalBodySpatialVelocityInWorld(context, body).rotational()
    assert np.all(np.isfinite(spin)) and np.linalg.norm(spin) < 40.0, spin
