"""replay.html and animations of real runs, the page checked in a real headless Chromium."""

import base64
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import swarmnav
from swarmnav.codes import MODE_COLOURS, MODES
from swarmnav.core.recording import dense_frames
from swarmnav.core.result import read_run
from swarmnav.outputs.replay import replay_data, write_replay

# Debian's chromium (.ci/run installs it); a browser a tool downloads for itself does not run here
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
BROWSER_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]  # fmt: skip
needs_browser = pytest.mark.skipif(
    CHROMIUM is None and os.environ.get("SWARMNAV_BROWSER_TESTS") != "required",
    reason="no chromium here (install Debian's chromium; .ci/run does)",
)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A real run to its end: the gap scenario, with leader changes and arrivals."""
    directory = tmp_path_factory.mktemp("gap-run")
    swarmnav.simulate(swarmnav.load_scenario("gap"), seed=2).save(directory)
    write_replay(directory)
    return directory


def page_data(path: Path) -> dict:
    html = path.read_text()
    match = re.search(r'<script id="swarmnav-data" type="application/json">(.*?)</script>', html, re.S)
    return json.loads(match.group(1).replace("<\\/", "</"))


def test_the_page_is_one_file_that_loads_nothing(run_dir):
    html = (run_dir / "replay.html").read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)
    assert "url(http" not in html and "fetch(" not in html and "import(" not in html
    assert "/*PLAYER_JS*/" not in html and "/*RUN_DATA*/" not in html  # everything inlined
    assert (run_dir / "replay.html").stat().st_size < 3_000_000


def test_the_packed_positions_are_the_trajectory_to_within_a_centimetre(run_dir):
    data = page_data(run_dir / "replay.html")
    trajectory = read_run(run_dir).trajectory
    frames = dense_frames(trajectory)
    q = data["quantization"]
    n = len(data["drones"])
    x = np.frombuffer(base64.b64decode(data["x"]), np.uint16).reshape(-1, n)
    y = np.frombuffer(base64.b64decode(data["y"]), np.uint16).reshape(-1, n)
    mode = np.frombuffer(base64.b64decode(data["mode"]), np.uint8).reshape(-1, n)
    assert data["frames"] == len(frames.t)  # a small run is not decimated
    present = x != 65535
    assert np.array_equal(present, np.isfinite(frames.x))
    assert np.abs(q["x0"] + x[present] / q["scale"] - frames.x[present]).max() < 0.01
    assert np.abs(q["y0"] + y[present] / q["scale"] - frames.y[present]).max() < 0.01
    assert np.array_equal(mode, frames.mode)
    kinds = {e["event"] for e in data["events"]}
    assert kinds >= {"leader", "arrival"} and "mode" not in kinds


def test_a_large_run_is_decimated_to_the_budget_and_keeps_its_last_frame(run_dir):
    data = replay_data(run_dir, max_drone_frames=500)
    times = np.frombuffer(base64.b64decode(data["times"]), np.float64)
    n = len(data["drones"])
    assert data["frames"] * n <= 500 + n and data["every"] > 1
    trajectory = read_run(run_dir).trajectory
    assert times[-1] == dense_frames(trajectory).t[-1]


def test_cli_replay_and_bad_input(run_dir, tmp_path):
    target = tmp_path / "page.html"
    done = subprocess.run([sys.executable, "-m", "swarmnav", "replay", str(run_dir), "--out", str(target)],
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert target.read_bytes() == (run_dir / "replay.html").read_bytes()  # same run, same page
    bad = subprocess.run([sys.executable, "-m", "swarmnav", "replay", str(tmp_path)], capture_output=True, text=True)
    assert bad.returncode == 2 and "not a run folder" in bad.stderr and "Traceback" not in bad.stderr


@pytest.mark.parametrize("file_format", ["gif", "mp4"])
def test_animation_is_written(run_dir, tmp_path, file_format):
    from swarmnav.outputs.animation import animate_run

    target = tmp_path / f"a.{file_format}"
    animate_run(run_dir, target, file_format, fps=5, speed=20.0)
    head = target.read_bytes()[:12]
    assert head.startswith(b"GIF89a") if file_format == "gif" else head[4:8] == b"ftyp"
    assert target.stat().st_size > 10_000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        instance = p.chromium.launch(executable_path=CHROMIUM, args=BROWSER_FLAGS)
        yield instance
        instance.close()


def open_replay(browser, run_dir, fragment=""):
    page = browser.new_page(viewport={"width": 1200, "height": 800})
    problems = []
    page.on("pageerror", lambda e: problems.append(str(e)))
    page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    page.goto((run_dir / "replay.html").as_uri() + fragment)
    page.wait_for_function("window.swarmnav && window.swarmnav.ready")
    return page, problems


def drawn_colour(page, drone):
    return page.evaluate(
        """(id) => { const c = document.getElementById('view'), r = window.devicePixelRatio || 1;
        const [x, y] = swarmnav.drawnAt(id);
        return Array.from(c.getContext('2d').getImageData(Math.round(x * r), Math.round(y * r), 1, 1).data); }""",
        drone,
    )


def hex_rgb(colour):
    return [int(colour[k : k + 2], 16) for k in (1, 3, 5)]


@needs_browser
def test_drones_are_drawn_where_the_trajectory_says(browser, run_dir):
    trajectory = read_run(run_dir).trajectory
    frames = dense_frames(trajectory)
    page, problems = open_replay(browser, run_dir)
    for k in (0, len(frames.t) // 3, len(frames.t) - 1):
        page.evaluate("(t) => swarmnav.setTime(t)", float(frames.t[k]))
        for i, drone in enumerate(frames.drones.tolist()):
            where = [float(frames.x[k, i]), float(frames.y[k, i])]
            expected = page.evaluate("([x, y]) => swarmnav.toScreen(x, y)", where)
            drawn = page.evaluate("(id) => swarmnav.drawnAt(id)", drone)
            assert np.hypot(drawn[0] - expected[0], drawn[1] - expected[1]) < 1.0, (k, drone)
            others = [page.evaluate("(id) => swarmnav.drawnAt(id)", o) for o in frames.drones.tolist() if o != drone]
            if min(np.hypot(o[0] - drawn[0], o[1] - drawn[1]) for o in others) > 20:
                # the pixel under the drone is its mode's colour: it was really painted there
                assert drawn_colour(page, drone)[:3] == hex_rgb(MODE_COLOURS[MODES[frames.mode[k, i]]]), (k, drone)
    assert problems == []


@needs_browser
def test_play_scrub_and_the_fragment_move_time(browser, run_dir):
    page, problems = open_replay(browser, run_dir, "#t=12.5&drone=2")
    assert page.evaluate("[swarmnav.state.t, swarmnav.state.selected]") == [12.5, 2]
    page.evaluate("location.hash = '#t=30'")
    page.wait_for_function("swarmnav.state.t === 30")
    page.locator("#scrub").fill("500")
    t_end = page.evaluate("swarmnav.data.times[swarmnav.data.frames - 1]")
    assert abs(page.evaluate("swarmnav.state.t") - t_end / 2) < t_end / 500
    assert "t=" in page.evaluate("location.hash")
    page.evaluate("swarmnav.setTime(0)")
    page.click("#play")
    page.wait_for_function("swarmnav.state.t > 1")
    page.click("#play")  # pause
    paused = page.evaluate("swarmnav.state.t")
    page.wait_for_timeout(300)
    assert page.evaluate("swarmnav.state.t") == paused and not page.evaluate("swarmnav.state.playing")
    frame_times = page.evaluate("Array.from(swarmnav.data.times.slice(0, 3))")
    page.evaluate("swarmnav.setTime(0)")
    page.click("#forward")
    assert page.evaluate("swarmnav.state.t") == frame_times[1]
    assert problems == []


@needs_browser
def test_a_click_on_a_drone_selects_it_and_an_event_mark_jumps_there(browser, run_dir):
    page, problems = open_replay(browser, run_dir, "#t=20")
    box = page.locator("#view").bounding_box()
    x, y = page.evaluate("swarmnav.drawnAt(3)")
    page.mouse.click(box["x"] + x, box["y"] + y)
    assert page.evaluate("swarmnav.state.selected") == 3
    assert page.locator('#drone-info dd[data-key="drone"]').inner_text() == "3"
    assert "drone=3" in page.evaluate("location.hash")
    events = page_data(run_dir / "replay.html")["events"]
    last = page.locator(".mark").count() - 1
    page.locator(".mark").nth(last).click()
    assert page.evaluate("[swarmnav.state.t, swarmnav.state.selected]") == [events[last]["t"], events[last]["drone"]]
    assert problems == []


@needs_browser
def test_the_page_is_not_blank(browser, run_dir, tmp_path):
    from PIL import Image

    page, problems = open_replay(browser, run_dir, "#t=25")
    shot = tmp_path / "replay.png"
    page.screenshot(path=str(shot))
    image = np.asarray(Image.open(shot).convert("RGB"))
    canvas = page.locator("#view").bounding_box()
    top, left = int(canvas["y"]), int(canvas["x"])
    view = image[top : top + int(canvas["height"]), left : left + int(canvas["width"])]
    colours = {tuple(c) for c in view.reshape(-1, 3)[::7]}
    not_white = (view.sum(axis=2) < 740).mean()
    assert len(colours) > 20 and 0.01 < not_white < 0.9  # obstacles, drones and trails, not a blank page
    grey_obstacle = (np.abs(view.astype(int) - [158, 158, 158]).sum(axis=2) < 10).mean()
    assert grey_obstacle > 0.001
    assert problems == []


def test_stress_writes_a_replay_of_each_failing_world(tmp_path):
    from swarmnav.experiments.stress import run_stress

    summary, trials = run_stress(2, controller="direct", first_seed=2, workers=1, out=tmp_path)  # seed 2 collides
    failing = [t for t in trials if not t.clean]
    assert failing, "direct flies into things: some world must fail"
    for t in failing:
        folder = tmp_path / "failing" / t.scenario["name"]
        assert (folder / "replay.html").stat().st_size > 0
        metrics = json.loads((folder / "metrics.json").read_text())
        assert metrics["obstacle_collisions"] + metrics["drone_collisions"] == t.collisions  # the same run again


def test_paper_report_links_the_replays(tmp_path):
    from swarmnav.experiments.batches import Variant, run_variants
    from swarmnav.experiments.paper import PaperRuns, ablation_rows, paper_report, table2, write_replays

    scn = swarmnav.load_scenario("paper", ["duration=20"])
    runs = run_variants(scn, [Variant("coaware", "coaware"), Variant("forcefield", "forcefield")], [0], workers=1)
    paper = PaperRuns(scn, [0], runs)
    pages = write_replays(paper, tmp_path)
    assert set(pages) == {"coaware", "forcefield"} and all(p.exists() for p in pages.values())
    relative = {c: p.relative_to(tmp_path) for c, p in pages.items()}
    report = paper_report(paper, table2(paper.controllers), ablation_rows(paper), relative)
    assert "[coaware](replays/coaware/replay.html)" in report


def test_recorded_beams_are_the_scan_the_drone_took(tmp_path):
    from swarmnav.core.world import rectangle_corners
    from swarmnav.testing import obstacles_from, scan

    scn = swarmnav.load_scenario("paper", ["record_beams=[1,3]", "duration=40"])
    result = swarmnav.simulate(scn, seed=0)
    plain = swarmnav.simulate(swarmnav.load_scenario("paper", ["duration=40"]), seed=0)
    assert result.trajectory.equals(plain.trajectory)  # recording changes nothing else
    beams = result.beams
    assert set(beams.column("drone").to_pylist()) == {1, 3}
    frames = dense_frames(result.trajectory)
    circles = [(*o.circle.center, o.circle.radius) for o in scn.obstacles if o.circle is not None]
    polygons = [o.polygon for o in scn.obstacles if o.polygon is not None]
    rectangles = [rectangle_corners(o.rectangle.center, o.rectangle.size, o.rectangle.angle)
                  for o in scn.obstacles if o.rectangle is not None]  # fmt: skip
    world = obstacles_from(circles, polygons + rectangles, extent=2000.0)
    ranges = beams.column("ranges").combine_chunks().flatten().to_numpy().reshape(beams.num_rows, -1)
    t, drone = beams.column("t").to_numpy(), beams.column("drone").to_numpy()
    checked = 0
    for row in range(0, beams.num_rows, 97):
        k, i = int(np.searchsorted(frames.t, t[row])), int(drone[row]) - 1
        others = [(frames.x[k, j], frames.y[k, j]) for j in range(frames.x.shape[1]) if j != i]
        expected = scan((frames.x[k, i], frames.y[k, i]), frames.heading[k, i], world, others=others)
        assert np.allclose(ranges[row], expected, rtol=1e-5, atol=1e-3, equal_nan=True), row
        checked += np.isfinite(expected).sum()
    assert checked > 10  # some beams hit something
    result.save(tmp_path)
    data = replay_data(tmp_path)
    assert data["beams"]["drones"] == [1, 3] and len(data["beams"]["angles"]) == scn.sensors.obstacle.beams


@needs_browser
def test_a_selected_drone_shows_its_recorded_beams(browser, tmp_path):
    swarmnav.simulate(swarmnav.load_scenario("paper", ["record_beams=[1]", "duration=40"]), seed=0).save(tmp_path)
    write_replay(tmp_path)
    page, problems = open_replay(browser, tmp_path, "#t=30&drone=1")
    returns = page.evaluate("swarmnav.beamReturns(1)")
    assert len(returns) == 31 and any(r is not None for r in returns)
    assert page.evaluate("swarmnav.beamReturns(2)") is None
    assert "return" in page.locator('#drone-info dd[data-key="beams"]').inner_text()
    assert problems == []
