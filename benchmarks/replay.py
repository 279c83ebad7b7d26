"""How fast the replay page plays, in Debian's headless Chromium, as one table.

For a ``paper`` run and ``fleet`` runs of N drones: the file's size, the time until the page is
ready, the frames per second it draws while playing (requestAnimationFrame-driven, so 60 at
most), and the mean time of one ``draw`` (many setTime calls in a row). Usage::

    python benchmarks/replay.py                       # paper and fleet at 1,000 and 10,000
    python benchmarks/replay.py --sizes 10000 --seconds 8
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import swarmnav
from swarmnav.outputs.replay import write_replay

FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]  # fmt: skip


def fleet_run(n: int, folder: Path) -> Path:
    side = max(1000, int((n * 1600) ** 0.5))
    scn = swarmnav.load_scenario("fleet", [f"swarm.count={n}", f"obstacle_field.count={n // 10}", f"arena.width={side}",
                                           f"arena.height={side}", "duration=100", "record_every=10"])  # fmt: skip
    swarmnav.simulate(scn, seed=1).save(folder)
    return folder


def measure(browser, page_path: Path, seconds: float) -> dict[str, float]:
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    start = time.perf_counter()
    page.goto(page_path.as_uri())
    page.wait_for_function("window.swarmnav && window.swarmnav.ready", timeout=120_000)
    ready = time.perf_counter() - start
    page.evaluate("document.getElementById('speed').value = '1'; swarmnav.state.speed = 1; swarmnav.setTime(0)")
    before = page.evaluate("swarmnav.state.framesDrawn")
    page.evaluate("swarmnav.play()")
    page.wait_for_timeout(int(seconds * 1000))
    played = page.evaluate("swarmnav.state.framesDrawn") - before
    page.evaluate("swarmnav.pause()")
    draw_ms = page.evaluate(
        """() => { const n = 40, t0 = performance.now(), end = swarmnav.data.times[swarmnav.data.frames - 1];
        for (let j = 0; j < n; j++) swarmnav.setTime((end * j) / n);
        return (performance.now() - t0) / n; }"""
    )
    page.close()
    if errors:
        raise SystemExit(f"{page_path}: JavaScript errors: {errors}")
    return {"ready_s": ready, "fps": played / seconds, "draw_ms": draw_ms}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1000,10000")
    parser.add_argument("--seconds", type=float, default=5.0, help="how long each page plays")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium")
    if chromium is None:
        raise SystemExit("needs Debian's chromium (apt-get install chromium)")
    with tempfile.TemporaryDirectory(prefix="swarmnav-replay-") as tmp:
        runs = {"paper": Path(tmp) / "paper"}
        swarmnav.simulate("paper", seed=0).save(runs["paper"])
        for n in (int(s) for s in args.sizes.split(",")):
            runs[f"fleet {n:,}"] = fleet_run(n, Path(tmp) / f"fleet-{n}")
        pages = {name: write_replay(folder) for name, folder in runs.items()}
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=FLAGS)
            rows = {name: measure(browser, page, args.seconds) for name, page in pages.items()}
            browser.close()
        print("| run | drones | frames | file (MB) | ready (s) | frames/s playing | one draw (ms) |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        for name, page in pages.items():
            from swarmnav.outputs.replay import replay_data

            data = replay_data(runs[name])
            r = rows[name]
            print(f"| {name} | {len(data['drones']):,} | {data['frames']:,} | {page.stat().st_size / 1e6:.1f} | "
                  f"{r['ready_s']:.2f} | {r['fps']:.0f} | {r['draw_ms']:.1f} |")  # fmt: skip


if __name__ == "__main__":
    main()
