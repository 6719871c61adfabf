"""`afx run` end to end: the run directory, its metrics and report, and failures midway."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from afx.main import app
from systems.run_directory import RunDirectory
from tests.conftest import REPO

SMOKE = REPO / "scenarios" / "smoke.yaml"


def test_afx_run_smoke_writes_run_directory(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = subprocess.run(
        [sys.executable, "-m", "afx", "run", str(SMOKE), "--out", str(out), "--quiet"],
        capture_output=True, text=True, cwd=REPO, timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout == "" and result.stderr == ""  # --quiet
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert abs(metrics["sim_time_s"] - 0.5) < 1e-6
    assert metrics["wall_time_s"] > 0 and metrics["real_time_factor"] > 0
    assert metrics["frames"] == 6  # 10 Hz over [0, 0.5]
    assert metrics["cameras"]["head"]["color_ms_mean"] > 0
    for frame in metrics["saved_frames"]:
        for kind in ("color", "depth", "label", "raw"):
            assert (out / frame[kind]).is_file()
    assert [f["index"] for f in metrics["saved_frames"]] == [0, 5]  # first and last
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert events[0]["event"] == "episode_start" and events[-1]["event"] == "episode_end"
    report = (out / "report.html").read_text()
    assert report.count("<img") == 6 and "mug_1" in report
    resolved = (out / "scenario.yaml").read_text()
    assert "goal: make a drink" in resolved


def test_help_for_every_command() -> None:
    runner = CliRunner()
    assert "run" in runner.invoke(app, ["--help"]).output
    output = runner.invoke(app, ["run", "--help"]).output
    for option in ("--out", "--scenario-text", "--quiet"):
        assert option in output


def test_failure_midway_keeps_what_was_produced(tmp_path: Path, monkeypatch) -> None:
    """A crash in the middle of a run leaves frames, events and a failed metrics.json."""
    original = RunDirectory.save_frame
    calls = {"n": 0}

    def failing_save(self, frame):
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError("disk full (simulated)")
        return original(self, frame)

    monkeypatch.setattr(RunDirectory, "save_frame", failing_save)
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["run", str(SMOKE), "--out", str(out), "--quiet",
                                      "--scenario-text", "{output: {frame_stride: 1}}"])
    assert result.exit_code == 1
    assert "disk full (simulated)" in result.output
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "failed" and "disk full" in metrics["error"]
    assert 0 < metrics["sim_time_s"] < 0.5
    assert (out / "images" / "head_0000_color.png").is_file()
    assert (out / "report.html").is_file()
    events = [json.loads(line)["event"] for line in (out / "events.jsonl").read_text().splitlines()]
    assert "error" in events and events[-1] == "episode_end"
