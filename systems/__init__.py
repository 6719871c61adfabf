"""Drake systems and diagram assembly: scenario schema, station, cameras, episode runner."""

from systems.errors import ScenarioError
from systems.scenario import Scenario, load_scenario

__all__ = ["Scenario", "ScenarioError", "load_scenario"]
