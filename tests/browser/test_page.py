"""The page of `prsviz html` in a real browser: Debian's Chromium, headless, driven through
chromedriver's W3C WebDriver protocol (a small client on the standard library, below), WebGL on
SwiftShader (Chromium's software path: `--enable-unsafe-swiftshader`). docs/html.md.

Run by scripts/test.sh (which installs chromium and chromium-driver); PRSVIZ_BIN names the
binary (default target/debug/prsviz), CHROMEDRIVER the driver (default chromedriver).
"""

import base64
import csv
import io
import json
import os
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("PRSVIZ_BIN", str(ROOT / "target" / "debug" / "prsviz"))
DRIVER = os.environ.get("CHROMEDRIVER", "chromedriver")
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
ELEMENT = "element-6066-11e4-a52e-4f735466cecf"


# How long a test waits for the browser to reach a state before calling it a hang: a page is
# ready in a few seconds on an idle 2-core machine; only a hang reaches five minutes.
HANG_SECS = 300


def wait_for(what, done, detail=lambda: ""):
    """Looks at `done()` every 50 ms until it holds; fails after HANG_SECS naming `what` (and
    `detail()`). The browser has no event to block on from here: its state is looked at."""
    deadline = time.monotonic() + HANG_SECS
    while not done():
        if time.monotonic() > deadline:
            raise AssertionError(f"waited {HANG_SECS} s for {what} {detail()}")
        time.sleep(0.05)


def prsviz(*args):
    return subprocess.run([BIN, *args], check=True, capture_output=True, text=True)


class Browser:
    """A headless Chromium session through chromedriver, with every network request refused:
    no host name resolves (`--host-resolver-rules`) and every proxy is a closed port, so
    anything the page asked for would fail, and its own Content-Security-Policy allows none."""

    def __init__(self, width=1280, height=900):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.driver = subprocess.Popen([DRIVER, f"--port={self.port}"],
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wait_for("chromedriver to listen", lambda: self._listening())
        args = ["--headless=new", "--no-sandbox", "--disable-gpu-sandbox",
                "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                f"--window-size={width},{height}", "--force-device-scale-factor=1",
                "--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=http://127.0.0.1:9",
                "--proxy-bypass-list=<-loopback>", "--disable-background-networking",
                "--allow-file-access-from-files"]
        caps = {"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": CHROMIUM, "args": args},
            "goog:loggingPrefs": {"browser": "ALL"}}}}
        self.session = self.call("POST", "/session", caps)["sessionId"]

    def _listening(self):
        try:
            self.call("GET", "/status")
            return True
        except OSError:
            return False

    def call(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(f"http://127.0.0.1:{self.port}{path}", data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=120) as r:
            return json.loads(r.read())["value"] if method != "GET" or path != "/status" else None

    def s(self, method, path, body=None):
        return self.call(method, f"/session/{self.session}{path}", body)

    def open(self, url):
        self.s("POST", "/url", {"url": url})

    def js(self, script, *args):
        return self.s("POST", "/execute/sync", {"script": script, "args": list(args)})

    def element(self, css):
        return self.s("POST", "/element", {"using": "css selector", "value": css})[ELEMENT]

    def click(self, css):
        self.s("POST", f"/element/{self.element(css)}/click", {})

    def click_at(self, css, dx, dy):
        """A mouse click `dx`, `dy` pixels from the element's centre."""
        eid = self.element(css)
        self.s("POST", "/actions", {"actions": [{"type": "pointer", "id": "mouse",
            "parameters": {"pointerType": "mouse"}, "actions": [
                {"type": "pointerMove", "origin": {ELEMENT: eid}, "x": int(dx), "y": int(dy)},
                {"type": "pointerDown", "button": 0}, {"type": "pointerUp", "button": 0}]}]})

    def screenshot(self, css):
        png = base64.b64decode(self.s("GET", f"/element/{self.element(css)}/screenshot"))
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))

    def console(self):
        return self.s("POST", "/se/log", {"type": "browser"})

    def close(self):
        try:
            self.s("DELETE", "")
        finally:
            self.driver.terminate()
            self.driver.wait(10)


@pytest.fixture(scope="module")
def browser():
    b = Browser()
    yield b
    b.close()


def load(browser, page):
    browser.open(page.as_uri())
    wait_for("the page to be ready", lambda: browser.js("return !!(window.prsviz && window.prsviz.ready)"),
             lambda: f"{browser.js('return window.prsviz && window.prsviz.errors')} {browser.console()}")


def test_page_loads_offline_and_gives_exports_rows(tmp_path, browser):
    """Loaded with the network refused: no console error, no request, no policy violation; its
    size is stated and within 2 MB; at every exported sample time the hook gives export's row
    (the same text parsed by two JSON readers: equal to the bit, well within 1e-12)."""
    page = tmp_path / "tilt.html"
    out = prsviz("html", "--trajectory", "tilt-circle", "--out", str(page))
    size = page.stat().st_size
    assert f"{size / 1e6:.2f} MB" in out.stderr, out.stderr
    assert size <= 2_000_000, size
    load(browser, page)
    assert browser.js("return window.prsviz.errors") == []
    logs = [m for m in browser.console() if m["level"] in ("SEVERE", "WARNING")]
    assert logs == [], logs
    requests = browser.js("return performance.getEntriesByType('resource').map(e => e.name)")
    assert all(r.startswith(("blob:", "data:")) for r in requests), requests
    export = tmp_path / "tilt.csv"
    prsviz("export", "--trajectory", "tilt-circle", "--out", str(export))
    rows = list(csv.DictReader(export.open()))
    assert len(rows) == browser.js("return window.prsviz.sampleTimes().length") == 801
    got = browser.js("return window.prsviz.sampleTimes().map(t => window.prsviz.poseAt(t))")
    worst = 0.0
    for row, pose in zip(rows, got):
        want = [float(row[k]) for k in ("t", "alpha", "beta", "z", "h1", "h2", "h3", "ici1", "ici2", "ici3")]
        have = [pose["t"], pose["alpha"], pose["beta"], pose["z"], *pose["h"], *pose["ici"]]
        worst = max(worst, max(abs(a - b) for a, b in zip(want, have)))
    assert worst <= 1e-12, worst


def mask(rgb):
    return rgb.sum(axis=2) < 3 * 128


def test_the_page_draws_the_wgpu_silhouette(tmp_path, browser):
    """At four poses of tilt-circle (t = 0, 1, 2, 3 s: the tilt 10° toward +β, +α, −β, −α) the
    page's mechanism, drawn black on white, and `prsviz render --silhouette` of the same samples
    and camera cover the same pixels: intersection over union at least 0.9. (The page and the
    frames are made of the same nine samples, so their rails are as long.)"""
    page = tmp_path / "nine.html"
    prsviz("html", "--trajectory", "tilt-circle", "--samples", "9", "--size", "640x400",
           "--out", str(page))
    frames = tmp_path / "frames"
    prsviz("render", "--trajectory", "tilt-circle", "--frames", "9", "--size", "640x400",
           "--silhouette", "--out", str(frames))
    load(browser, page)
    browser.js("window.prsviz.silhouette(true)")
    masks = []
    for k, t in enumerate([0.0, 1.0, 2.0, 3.0]):
        browser.js("window.prsviz.seek(arguments[0])", t)
        ours = mask(browser.screenshot("#view"))
        theirs = mask(np.asarray(Image.open(frames / f"frame_{k:05d}.png").convert("RGB")))
        assert ours.shape == theirs.shape == (400, 640)
        iou = (ours & theirs).sum() / (ours | theirs).sum()
        print(f"t = {t} s: IoU {iou:.4f} over {(ours | theirs).sum()} pixels")
        assert iou >= 0.9, (t, iou)
        masks.append(theirs)
    # The poses differ: each pair of silhouettes is further apart than page and frame are.
    for a in range(4):
        for b in range(a + 1, 4):
            assert (masks[a] & masks[b]).sum() / (masks[a] | masks[b]).sum() < 0.97
    assert browser.js("return window.prsviz.errors") == []


def test_play_scrub_and_map_move_the_pose(tmp_path, browser):
    """Play advances time; the scrub bar moves to the time asked; a click on the map moves the
    pose to the trajectory's sample nearest the click."""
    page = tmp_path / "tilt.html"
    prsviz("html", "--trajectory", "tilt-circle", "--out", str(page))
    load(browser, page)
    assert browser.js("return window.prsviz.time()") == 0.0
    browser.click("#play")
    assert browser.js("return window.prsviz.isPlaying()")
    # Until the page's own clock has moved on (however slowly frames come), then pause.
    wait_for("playback to advance", lambda: browser.js("return window.prsviz.time()") > 0.2)
    browser.click("#play")
    played = browser.js("return window.prsviz.time()")
    assert 0.2 < played < 8.0, played
    assert not browser.js("return window.prsviz.isPlaying()")
    # The scrub bar: a click at three quarters of its track (its thumb is 16 px wide).
    width = browser.js("return document.getElementById('scrub').getBoundingClientRect().width")
    browser.click_at("#scrub", 0.25 * (width - 16), 0)
    t = browser.js("return window.prsviz.time()")
    assert abs(t - 6.0) < 0.15, t
    # The map: a click at α = 0, β = −10° (the circle's bottom, t = 2 s and 6 s).
    size = browser.js("return document.getElementById('map').getBoundingClientRect().width")
    half = 60.0
    browser.click_at("#map", 0, 10.0 / (2 * half) * size)
    pose = browser.js("return window.prsviz.poseAt(window.prsviz.time())")
    assert abs(pose["beta"] + np.radians(10)) < np.radians(1.5), pose
    assert abs(pose["alpha"]) < np.radians(1.5), pose
    assert browser.js("return window.prsviz.errors") == []


def test_a_notebook_shows_the_page_in_its_iframe(tmp_path, browser):
    """`_repr_html_` (what Jupyter puts in the notebook) is a sandboxed iframe whose page
    starts, draws, and answers the hook inside it, for a trajectory's page and a design's."""
    import prsviz
    mech = prsviz.Mechanism.preset("paper")
    for name, cell in [("page", prsviz.html(mech, "tilt-circle", samples=101)._repr_html_()),
                       ("design", mech.page()._repr_html_())]:
        host = tmp_path / f"{name}.html"
        host.write_text(f"<!DOCTYPE html><html><body><h1>a notebook</h1>{cell}</body></html>")
        browser.open(host.as_uri())
        browser.s("POST", "/frame", {"id": {ELEMENT: browser.element("iframe")}})
        wait_for(f"the {name} in its iframe to be ready",
                 lambda: browser.js("return !!(window.prsviz && window.prsviz.ready)"))
        assert browser.js("return window.prsviz.ready"), name
        assert browser.js("return window.prsviz.errors") == [], name
        assert browser.js("return window.prsviz.renders") >= 1, name
        assert (browser.screenshot("#view").std(axis=(0, 1)) > 5).all(), name
        if name == "design":
            # One pose: each plot's series is constant (to rounding), padded to ±5 % of its
            # size, not rounding stretched to the plot's height.
            for lo, hi in browser.js("return window.prsviz.plotRanges"):
                size = max(abs(lo), abs(hi))
                assert hi - lo > 0.05 * size, (lo, hi)
        browser.s("POST", "/frame", {"id": None})
    logs = [m for m in browser.console() if m["level"] == "SEVERE"]
    assert logs == [], logs
