"""Schema errors name the file and the field path, and the CLI exits with code 2."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from afx.main import app
from systems import ScenarioError, load_scenario
from systems.layout import resolve_layout
from tests.conftest import REPO

SMOKE = REPO / "scenarios" / "smoke.yaml"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


def _cli_error(args: list[str]) -> tuple[int, str]:
    result = CliRunner().invoke(app, args)
    return result.exit_code, " ".join(result.output.split())


def test_misspelt_key_exits_2_with_file_and_field(tmp_path: Path) -> None:
    text = SMOKE.read_text().replace("head_tilt_deg: 35", "head_tilt_dge: 35")
    bad = _write(tmp_path, text)
    code, output = _cli_error(["run", str(bad), "--out", str(tmp_path / "run")])
    assert code == 2
    assert f"{bad}: robot.head_tilt_dge: unknown field" in output
    assert not (tmp_path / "run").exists()


def test_unknown_category_exits_2_with_file_and_field(tmp_path: Path) -> None:
    text = SMOKE.read_text().replace("category: box", "category: boxx")
    bad = _write(tmp_path, text)
    code, output = _cli_error(["run", str(bad), "--out", str(tmp_path / "run")])
    assert code == 2
    assert f"{bad}: objects[1].category: unknown category 'boxx'" in output
    assert "mug" in output  # the message lists the known categories


def test_missing_file_exits_2(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    code, output = _cli_error(["run", str(missing), "--out", str(tmp_path / "run")])
    assert code == 2
    assert f"{missing}: no such scenario file" in output


def test_override_errors_name_scenario_text(tmp_path: Path) -> None:
    code, output = _cli_error(["run", str(SMOKE), "--out", str(tmp_path / "r"),
                               "--scenario-text", "{robot: {model: wheelie}}"])
    assert code == 2
    assert "robot.model: unknown robot model 'wheelie'" in output


@pytest.mark.parametrize(
    ("override", "path", "reason"),
    [
        ("{room: {furniture: [{name: t, kind: table, xy: [0, x]}]}}", "room.furniture[0].xy[1]",
         "expected a number"),
        ("{perception: !Magic {}}", "perception", "unknown tag !Magic"),
        ("{cameras: {head: {widht: 3}}}", "cameras.head.widht", "unknown field"),
        ("{robot: {motion: [{time: 1.0, arm: [1, 2]}]}}", "robot.motion[0].arm", "7 joint angles"),
        ("{simulation_duration: -1}", "simulation_duration", "positive"),
        ("{task: {goal_place: attic}}", "task.goal_place", "no furniture named 'attic'"),
        ("[1, 2", "line 1", "not valid YAML"),
    ],
)
def test_field_paths_in_messages(override: str, path: str, reason: str) -> None:
    with pytest.raises(ScenarioError) as caught:
        load_scenario(SMOKE, scenario_text=override)
    assert f": {path}: " in str(caught.value)
    assert reason in str(caught.value)
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize(
    ("override", "path", "reason"),
    [
        ("{objects: [{category: laptop, surface: table, xy: [0.55, 0.0]}]}", "objects[0].xy",
         "does not fit"),
        ("{objects: [{category: mug, surface: sofa}]}", "objects[0].surface", "no furniture named"),
        ("{objects: [{category: mug, variant: 99, surface: table}]}", "objects[0].variant",
         "has variants"),
        ("{objects: [{category: mug, surface: table}, {category: mug, surface: table}]}",
         "objects[1].xy", "overlaps"),
        ("{objects: [], sample_objects: [{count: 200, categories: [laptop], surfaces: [table]}]}",
         "sample_objects[0].count", "full"),
        ("{objects: [], room: {furniture: [{name: s, kind: side_table, size: [0.2, 0.2, 0.5]}]},"
         " task: {goal_place: s}, sample_objects: [{count: 1, categories: [laptop], surfaces: [s]}]}",
         "sample_objects[0].surfaces", "fits on none"),
    ],
)
def test_layout_errors(override: str, path: str, reason: str) -> None:
    scenario = load_scenario(SMOKE, scenario_text=override)
    with pytest.raises(ScenarioError) as caught:
        resolve_layout(scenario, str(SMOKE))
    assert f"{SMOKE}: {path}: " in str(caught.value)
    assert reason in str(caught.value)


def test_scenario_text_overrides_file() -> None:
    scenario = load_scenario(SMOKE, scenario_text="{simulation_duration: 0.25, robot: {head_tilt_deg: 10}}")
    assert scenario.simulation_duration == 0.25
    assert scenario.robot.head_tilt_deg == 10
    assert scenario.cameras["head"].width == 320  # untouched fields keep the file's values


def test_resolved_scenario_round_trips(tmp_path: Path) -> None:
    from systems.scenario import dump_scenario

    scenario = load_scenario(REPO / "scenarios" / "build_workspace.yaml")
    path = tmp_path / "resolved.yaml"
    path.write_text(dump_scenario(scenario))
    again = load_scenario(path)
    assert dump_scenario(again) == dump_scenario(scenario)
