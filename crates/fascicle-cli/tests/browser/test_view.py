"""`fascicle view` in a real browser: headless Chromium (Debian's `chromium`) driven by
Playwright. Painting is done with mouse events on the canvas, as a user does it; the page's own
functions are never called (the tests read pixels and the page's frame timings only).

Run: FASCICLE_BIN=target/release/fascicle python -m pytest -q crates/fascicle-cli/tests/browser
Skips, with the reason, where Chromium or Playwright is missing. ../shared/data/triceps-raw.stl
is used when present.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import time
import urllib.error
import urllib.request
from contextlib import contextmanager
from pathlib import Path

import pytest

playwright_api = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None:
    pytest.skip("no chromium on PATH (apt-get install chromium)", allow_module_level=True)

ROOT = Path(__file__).resolve().parents[4]
BIN = os.environ.get("FASCICLE_BIN", str(ROOT / "target" / "release" / "fascicle"))
TRICEPS = ROOT.parent / "shared" / "data" / "triceps-raw.stl"
VIEWPORT = {"width": 1100, "height": 760}
# Speed is measured and printed here (the goals: ready in 2 s, 5 s for 250,000 fascicles, an
# orbit frame in 100 ms), but only a pathological slowdown fails a test: timings belong to
# benchmarks, and a loaded CI machine must not turn them red.
SLACK = 10


def fascicle(*args, cwd=None):
    done = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, cwd=cwd)
    assert done.returncode == 0, done.stderr
    return done.stdout


@contextmanager
def viewer(*args):
    """A running `fascicle view ARGS --port 0`; yields its address; stops it with Ctrl-C."""
    proc = subprocess.Popen([BIN, "view", *map(str, args), "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        address = None
        for line in proc.stdout:
            m = re.search(r"(http://127\.0\.0\.1:\d+/[0-9a-f]{32}/)", line)
            if m:
                address = m.group(1)
                break
        assert address, proc.stderr.read()
        yield address
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            code = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise AssertionError("Ctrl-C did not stop the viewer")
    assert code == 0, f"the viewer ended with {code}"


@pytest.fixture(scope="module")
def browser():
    with playwright_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=[
            "--use-gl=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def biceps_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("biceps") / "run"
    fascicle("run", "--phantom", "biceps", "-o", out, "-q")
    return out


class Page:
    """A page of the viewer with its console errors collected."""

    def __init__(self, browser, address):
        self.page = browser.new_page(viewport=VIEWPORT)
        self.errors = []
        self.requests = []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.goto(address)
        self.page.wait_for_selector("body[data-ready]", state="attached", timeout=60000)
        assert self.page.evaluate("document.body.dataset.ready") == "1", self.log()

    def log(self):
        return self.page.inner_text("#log")

    def button(self, text):
        self.page.get_by_role("button", name=text, exact=True).click()
        self.frames()

    def frames(self, n=2):
        self.page.evaluate(
            "n => new Promise(ok => { const f = k => k ? requestAnimationFrame(() => f(k - 1)) : ok(); f(n); })",
            n)

    def canvas_center(self):
        box = self.page.locator("#canvas").bounding_box()
        return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2

    def click_canvas(self, dx=0.0, dy=0.0):
        x, y = self.canvas_center()
        self.page.mouse.click(x + dx, y + dy)
        self.frames()

    def areas(self):
        """The regions listed: {name: faces}."""
        rows = self.page.eval_on_selector_all(
            "#areas tr", "rows => rows.map(r => [r.cells[0].innerText, r.cells[1].innerText])")
        return {name.strip(): int(re.search(r"(\d+) faces", text).group(1)) for name, text in rows}

    def pixels(self):
        """Counts of the canvas's pixels: not white, orange-ish (origin), blue-ish (insertion)."""
        return self.page.evaluate("""() => {
            const src = document.getElementById('canvas');
            const c = document.createElement('canvas');
            c.width = src.width; c.height = src.height;
            const g = c.getContext('2d');
            g.drawImage(src, 0, 0);
            const d = g.getImageData(0, 0, c.width, c.height).data;
            let ink = 0, orange = 0, blue = 0;
            for (let i = 0; i < d.length; i += 4) {
                const [r, gg, b] = [d[i], d[i + 1], d[i + 2]];
                if (r < 235 || gg < 235 || b < 235) ink++;
                if (r > 200 && gg > 90 && gg < 190 && b < 120) orange++;
                if (b > 170 && r < 140 && gg < 170) blue++;
            }
            return { ink, orange, blue, total: d.length / 4 };
        }""")

    def orbit_frame_ms(self, steps=40):
        """The median time between frames while a drag turns the view: the mouse moves faster
        than frames are drawn, so each frame starts as soon as the one before has ended."""
        x, y = self.canvas_center()
        self.page.evaluate("window.fascicleView.drawnAt.length = 0")
        self.page.mouse.move(x, y)
        self.page.mouse.down()
        self.page.mouse.move(x + 300, y + 60, steps=steps)
        self.page.mouse.up()
        self.frames(2)
        drawn = self.page.evaluate("window.fascicleView.drawnAt")
        gaps = sorted(b - a for a, b in zip(drawn, drawn[1:]))
        assert len(gaps) >= 3, drawn
        return gaps[len(gaps) // 2]

    def drag(self, path, button="left"):
        self.page.mouse.move(*path[0])
        self.page.mouse.down(button=button)
        for p in path[1:]:
            self.page.mouse.move(*p, steps=2)
        self.page.mouse.up(button=button)
        self.frames()

    def run_and_wait(self, timeout=600):
        self.button("run")
        deadline = time.time() + timeout
        while "showing " not in self.log():
            assert "failed" not in self.log() and "error" not in self.log().lower(), self.log()
            assert time.time() < deadline, self.log()
            time.sleep(0.5)
        self.page.wait_for_timeout(300)


def test_the_page_shows_a_run_without_errors_and_is_quick(browser, biceps_run):
    with viewer(biceps_run) as address:
        start = time.time()
        p = Page(browser, address)
        wall = time.time() - start
        ready_ms = p.page.evaluate("window.fascicleView.readyMs")
        assert p.errors == []
        assert ready_ms < 2000 * SLACK, f"ready after {ready_ms:.0f} ms ({wall:.2f} s wall)"
        px = p.pixels()
        # The muscle covers a good part of the canvas; seen from above, its origins are
        # orange, from below its insertion blue.
        assert px["ink"] > 0.05 * px["total"], px
        p.button("-z")
        assert p.pixels()["orange"] > 500, p.pixels()
        p.button("+z")
        assert p.pixels()["blue"] > 500, p.pixels()
        p.button("-y")
        assert p.page.inner_text("#numbers").count("1000 of 1000") == 2
        # Orbit: a drag turns the view; each frame well under 100 ms.
        before = p.pixels()
        per_frame_ms = p.orbit_frame_ms()
        assert per_frame_ms < 100 * SLACK, per_frame_ms
        assert p.pixels() != before, "the drag turned the muscle"
        print(f"biceps (1000 fascicles): ready {ready_ms:.0f} ms, orbit frame {per_frame_ms:.1f} ms")
        # A click on a fascicle tells its length and pennation.
        p.button("+x")
        hits = 0
        for dx in range(-40, 41, 8):
            p.click_canvas(dx, 0)
            hits += "length" in p.page.inner_text("#info")
        assert hits > 0
        info = p.page.inner_text("#info")
        assert re.search(r"length \d+\.\d mm", info) and "pennation" in info, info


def test_paint_the_cylinder_caps_save_and_run_like_top_and_bottom(browser, tmp_path):
    surface = tmp_path / "cylinder.stl"
    fascicle("phantom", "cylinder", "-o", surface, "-q")
    save = tmp_path / "painted"
    with viewer(surface, "--save-to", save) as address:
        p = Page(browser, address)
        assert p.errors == []
        assert set(p.areas()) == {"origin 1", "insertion"}, "auto's caps at first"
        p.button("fill")
        # Erase both caps (fill with free), then paint them again, top as the origin.
        p.button("free")
        p.button("-z")
        p.click_canvas()
        p.button("+z")
        p.click_canvas()
        assert p.areas() == {}, p.areas()
        p.button("origin 1")
        p.button("-z")
        p.click_canvas()
        p.button("insertion")
        p.button("+z")
        p.click_canvas()
        areas = p.areas()
        assert set(areas) == {"origin 1", "insertion"} and areas["origin 1"] > 10, areas
        p.button("undo")
        assert set(p.areas()) == {"origin 1"}
        p.button("+z")
        p.click_canvas()
        # A ring grown, then shrunk, gives the cap back; undo takes each step back.
        p.button("grow")
        grown = p.areas()["insertion"]
        assert grown > areas["insertion"]
        p.button("shrink")
        assert p.areas() == areas, p.areas()
        p.button("undo")
        assert p.areas()["insertion"] == grown
        p.button("undo")
        assert p.areas() == areas, p.areas()
        p.button("save")
        painting = json.loads((save / "painting.json").read_text())
        assert {r["group"]: r["faces"] for r in painting["regions"]["regions"]} == {
            "origin-1": areas["origin 1"], "insertion": areas["insertion"]}
        assert p.page.inner_text("#command") == painting["command"]
        assert "--origin group:origin-1 --insertion group:insertion" in painting["command"]
        p.run_and_wait()
        assert p.errors == []
    ref = tmp_path / "ref"
    fascicle("run", surface, "--origin", "top", "--insertion", "bottom", "-o", ref, "-q")
    run = save / "run-1"
    assert (run / "fascicles.csv").read_bytes() == (ref / "fascicles.csv").read_bytes()
    assert (run / "mesh.msh").read_bytes() == (ref / "mesh.msh").read_bytes()


def test_a_surface_that_repair_changes_keeps_the_painted_regions(browser, tmp_path):
    if not TRICEPS.is_file():
        pytest.skip(f"{TRICEPS} is not here")
    save = tmp_path / "painted"
    with viewer(TRICEPS, "--save-to", save) as address:
        p = Page(browser, address)
        assert p.errors == []
        numbers = p.page.inner_text("#numbers")
        faces = int(re.search(r"faces\s+(\d+) \(as repaired\)", numbers).group(1))
        in_file = int(re.search(r"faces in the file\s+(\d+)", numbers).group(1))
        assert faces != in_file, "repair changes this surface"
        before = p.areas()
        # Lassos over the upper and the lower fifth of the view paint origin 1 and the
        # insertion; a brush stroke down the middle paints origin 2.
        box = p.page.locator("#canvas").bounding_box()
        x0, y0, w, h = box["x"], box["y"], box["width"], box["height"]

        def band(top, bottom):
            return [(x0 + 5, y0 + top * h), (x0 + w - 5, y0 + top * h),
                    (x0 + w - 5, y0 + bottom * h), (x0 + 5, y0 + bottom * h),
                    (x0 + 6, y0 + top * h)]
        p.button("origin 1")
        p.button("lasso")
        p.drag(band(0.01, 0.2))
        p.button("insertion")
        p.drag(band(0.8, 0.99))
        p.button("origin 2")
        p.button("brush")
        p.drag([(x0 + 0.5 * w + dx, y0 + 0.5 * h + 3 * dx) for dx in range(-20, 21, 4)])
        after = p.areas()
        assert after != before and after.get("origin 1", 0) > 0 and after.get("insertion", 0) > 0
        p.button("save")
        p.run_and_wait()
        assert p.errors == []
    painting = json.loads((save / "painting.json").read_text())
    painted = {r["group"]: r for r in painting["regions"]["regions"]}
    report = json.loads((save / "run-1" / "report.json").read_text())
    specs = {s["spec"]: s["faces"] for s in report["attach"]["specs"]}
    assert specs == {f"group:{g}": r["faces"] for g, r in painted.items()}
    assert report["surface"]["triangles"] == faces
    origin_area = sum(r["area"] for g, r in painted.items() if g.startswith("origin"))
    assert abs(report["attach"]["origin_area"] - origin_area) < 1e-6 * origin_area
    assert abs(report["attach"]["insertion_area"] - painted["insertion"]["area"]) < 1e-6 * origin_area
    assert report["fascicles"]["reached_insertion"] >= 0.9 * report["fascicles"]["seeded"]


def status_of(url, headers=None, data=None):
    req = urllib.request.Request(url, headers=headers or {}, data=data)
    try:
        with urllib.request.urlopen(req) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def test_requests_need_the_token_this_host_and_a_plain_name(biceps_run):
    with viewer(biceps_run) as address:
        root = address.rsplit("/", 2)[0]
        assert status_of(address)[0] == 200
        assert status_of(root + "/scene.json")[0] == 403
        assert status_of(root + "/" + "0" * 32 + "/scene.json")[0] == 403
        assert status_of(address + "files/report.json")[0] == 200
        assert status_of(address + "files/report.json", {"Host": "evil.example:80"})[0] == 403
        assert status_of(address + "files/report.json", {"Origin": "http://evil.example"})[0] == 403
        for bad in ["files/..%2Freport.json", "files/%2e%2e%2f%2e%2e%2fetc%2fpasswd",
                    "files/../../Cargo.toml", "files/.hidden", "nothing-here"]:
            assert status_of(address + bad)[0] == 404, bad
        code, body = status_of(address + "save", data=b"\x01\x02")
        assert code == 422 and b"face codes" in body, body
        assert not (biceps_run / "painted.obj").exists()


def test_one_self_contained_page_opens_offline(browser, biceps_run, tmp_path):
    html = tmp_path / "view.html"
    fascicle("view", biceps_run, "--html", html, "-q")
    p = Page(browser, html.as_uri())
    assert p.errors == []
    assert all(u.startswith(("file:", "data:")) for u in p.requests), p.requests
    assert p.pixels()["ink"] > 0.05 * p.pixels()["total"]
    p.button("-z")
    assert p.pixels()["orange"] > 500, p.pixels()
    assert p.page.locator("#save").is_disabled() and p.page.locator("#run").is_disabled()


@pytest.mark.skipif(not os.environ.get("FASCICLE_VIEW_BIG"),
                    reason="set FASCICLE_VIEW_BIG=1: a run of 250,000 fascicles (35 s, 4.6 GB of files)")
def test_a_run_of_250000_fascicles_opens_quickly(browser, tmp_path):
    out = tmp_path / "big"
    fascicle("run", "--phantom", "biceps", "--seeds", "250000", "-o", out, "-q")
    with viewer(out) as address:
        p = Page(browser, address)
        ready_ms = p.page.evaluate("window.fascicleView.readyMs")
        assert p.errors == []
        assert ready_ms < 5000 * SLACK, ready_ms
        per_frame_ms = p.orbit_frame_ms()
        assert per_frame_ms < 100 * SLACK, per_frame_ms
        print(f"250,000 fascicles: ready {ready_ms:.0f} ms, orbit frame {per_frame_ms:.1f} ms")
