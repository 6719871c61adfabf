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
