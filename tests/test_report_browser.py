"""A generated report in headless Chromium: it loads without console errors, its images decode,
its charts and the Meshcat replay are there, and a screenshot is saved."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from evaluation.report import write_report
from systems.episode import run_episode
from systems.layout import resolve_layout
from systems.outcomes import GoalOutcome, SubTaskOutcome
from systems.scenario import load_scenario
from tests.conftest import REPO

sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (the test extra)")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
pytestmark = pytest.mark.skipif(not Path(CHROMIUM).exists(),
                                reason="Debian's chromium package (make test installs it)")
SCREENSHOTS = Path(os.environ.get("AFX_SCREENSHOT_DIR", REPO / "runs" / "screenshots"))


def _open(page_path: Path, screenshot: Path) -> tuple[list[str], dict]:
    """Console errors and page facts of ``page_path`` in headless Chromium."""
    errors: list[str] = []
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=CHROMIUM, headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
            page.on("requestfailed", lambda r: errors.append(f"request failed: {r.url}"))
            page.goto(page_path.as_uri(), wait_until="load")
            facts = page.evaluate("""() => ({
                images: Array.from(document.images).map(i => [i.complete, i.naturalWidth]),
                svgs: document.querySelectorAll('.chart svg').length,
                iframes: document.querySelectorAll('iframe.replay').length,
                headings: Array.from(document.querySelectorAll('h2')).map(h => h.textContent),
            })""")
            replay = next((f for f in page.frames if f != page.main_frame), None)
            if replay is not None:
                replay.wait_for_selector("canvas", timeout=30_000)
                facts["replay_canvas"] = replay.evaluate(
                    "() => document.querySelectorAll('canvas').length")
            page.wait_for_timeout(500)
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(screenshot), full_page=True)
        finally:
            browser.close()
    return errors, facts


def test_run_report_opens_in_chromium(tmp_path: Path) -> None:
    scenario = load_scenario(REPO / "scenarios" / "smoke.yaml",
                             scenario_text="{simulation_duration: 0.3, output: {replay: true}}")
    run_dir = tmp_path / "run"
    result = run_episode(scenario, run_dir, layout=resolve_layout(scenario, "smoke.yaml"))
    assert result.status == "ok" and result.recorded["replay"] == "replay.html"
    # Sub-task outcomes as the executor records them, so the goal section has content.
    metrics = json.loads((run_dir / "metrics.json").read_text())
    metrics["goal"] = GoalOutcome("make a drink", "oracle", "physics", [SubTaskOutcome(
        task="drink water with something", chosen_object="mug_1", chosen_category="mug",
        chosen_score=0.93, reasoning=True, grasp=True, place=False, attempts=1,
        failure="place: the object does not rest on the goal top",
        phase_times_s={"perceive": 0.4, "execution": 6.0})]).to_json()
    (run_dir / "metrics.json").write_text(json.dumps(metrics))
    page = write_report(run_dir)

    errors, facts = _open(page, SCREENSHOTS / "run_report.png")
    assert errors == []
    assert len(facts["images"]) >= 6 and all(done and width > 0 for done, width in facts["images"])
    assert facts["svgs"] >= 3  # step bars, phase times, map, joints
    assert facts["iframes"] == 1 and facts["replay_canvas"] >= 1
    assert {"Goal and sub-tasks", "Map and motion", "Replay"} <= set(facts["headings"])
    assert (SCREENSHOTS / "run_report.png").stat().st_size > 10_000


def test_sweep_report_opens_in_chromium(tmp_path: Path) -> None:
    """A sweep page from real outcome records: charts and tables, no console errors."""
    from tests.test_sweep import _goal

    out = tmp_path / "sweep"
    out.mkdir()
    trials = [{"id": f"t{k}", "index": k, "labels": {"task": task, "method": method},
               "dir": f"trials/t{k}"}
              for k, (task, method) in enumerate([("drink", "oracle"), ("drink", "noun"),
                                                  ("stir", "oracle"), ("stir", "noun")])]
    steps = [(True, True, True), (False, True, True), (True, False, False), (True, True, False)]
    records = [{"id": t["id"], "labels": t["labels"], "status": "ok", "wall_time_s": 50.0,
                "goal": _goal(t["labels"]["method"], s)} for t, s in zip(trials, steps)]
    (out / "sweep.json").write_text(json.dumps({"axes": ["task", "method"], "trials": trials}))
    (out / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    errors, facts = _open(write_report(out), SCREENSHOTS / "sweep_report.png")
    assert errors == []
    assert facts["svgs"] == 2 and facts["iframes"] == 0  # steps by method, time per phase
    assert "Cumulative success by step" in facts["headings"]
