#!/usr/bin/python3
"""`ppsim view` in headless Chromium (docs/view.md, "The browser test").

Usage: test_view_browser.py PPSIM SOURCE_DIR WORK_DIR

Runs the small staged model tests/configs/view/staged_canopy.toml, writes its page, and drives the page through its
URL (#t=SECONDS, #click=keytick:NAME, #clean=1): the page writes what it did (loaded, console errors, WebGL, the
time shown, the element clicked) into <pre id="ppsim-status">, which `chromium --dump-dom` prints. Checks: the page
loads with no console error and WebGL; clicking the key-time tick of the release sets the time to its key time;
playing advances the time at the speed chosen; a screenshot at t = 0 and one after the release (a key time) are
not blank and differ around the bodies that moved (where the page says they are on the screen).
Exit 77 (ctest SKIP_RETURN_CODE) only when Chromium cannot start; every other failure is exit 1.
"""
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np
from matplotlib import image as mpimg

SKIP = 77
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--mute-audio"]
BACKGROUND = np.array([0x9f, 0xc3, 0xe6]) / 255.0  # the scene's sky colour (page.html)


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def find_chromium():
    for name in (os.environ.get("PPSIM_CHROMIUM", ""), "chromium", "chromium-browser", "google-chrome"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def chromium(browser, args, timeout=120):
    with tempfile.TemporaryDirectory(prefix="ppsim_view_chromium_") as profile:
        return subprocess.run([browser] + FLAGS + ["--user-data-dir=" + profile] + args, capture_output=True, text=True,
                              timeout=timeout)


def status_of(browser, url, budget_ms=5000):
    r = chromium(browser, [f"--virtual-time-budget={budget_ms}", "--window-size=900,700", "--dump-dom", url])
    m = re.search(r'<pre id="ppsim-status"[^>]*>(.*?)</pre>', r.stdout, re.S)
    if not m:
        fail(f"no status element in the page's DOM for {url} (chromium exit {r.returncode}): {r.stderr[-2000:]}")
    return json.loads(html.unescape(m.group(1)))


def screenshot(browser, url, png):
    if os.path.exists(png):
        os.remove(png)
    r = chromium(browser, ["--virtual-time-budget=5000", "--window-size=900,700", "--screenshot=" + png, url])
    if not os.path.exists(png):
        fail(f"chromium wrote no screenshot of {url} (exit {r.returncode}): {r.stderr[-2000:]}")
    return mpimg.imread(png)[:, :, :3]


def main():
    ppsim, src, work = sys.argv[1:4]
    browser = find_chromium()
    if not browser:
        print("SKIP: no chromium on PATH (scripts/setup installs Debian's chromium)")
        sys.exit(SKIP)
    try:
        probe = chromium(browser, ["--dump-dom", "about:blank"], timeout=90)
    except (OSError, subprocess.TimeoutExpired) as e:
        print(f"SKIP: chromium ({browser}) cannot start: {e}")
        sys.exit(SKIP)
    if probe.returncode != 0 or "<html" not in probe.stdout:
        print(f"SKIP: chromium ({browser}) cannot start (exit {probe.returncode}): {probe.stderr[-1000:]}")
        sys.exit(SKIP)

    os.makedirs(work, exist_ok=True)
    h5, page = os.path.join(work, "run.h5"), os.path.join(work, "drop.html")
    for cmd in ([ppsim, "run", os.path.join(src, "tests/configs/view/staged_canopy.toml"), "--out", h5, "--quiet"],
                [ppsim, "view", h5, "-o", page]):
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            fail(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr}")
    with h5py.File(h5) as f:
        names = list(f["keytimes/names"].asstr()[:])
        release = float(f["keytimes/time"][0, names.index("release")])
    url = "file://" + os.path.abspath(page)

    # Loads with no console error, with WebGL, at the time asked for.
    for t in (0.0, 1.2):
        s = status_of(browser, f"{url}#t={t}")
        if not s["loaded"] or s["errors"] or not s["webgl"]:
            fail(f"#t={t}: expected loaded, no errors, WebGL; found {s}")
        if abs(s["time"] - t) > 1e-9:
            fail(f"#t={t}: expected the page at t = {t}, found {s['time']}")
    print("loads without console errors, WebGL on, time set from the URL")

    # Clicking the key-time tick of the release jumps to its key time.
    s = status_of(browser, f"{url}#click=keytick:release")
    if s["errors"] or s["clicked"] != "keytick:release" or abs(s["time"] - release) > 1e-6:
        fail(f"#click=keytick:release: expected the time {release} after the click, no errors; found {s}")
    print(f"clicking the tick 'release' set t = {s['time']} (key time {release})")

    # Playing advances the time at the speed chosen (0.25×) of the page's frame clock. That clock runs on the
    # compositor's frames, which a loaded machine spaces out beyond the virtual-time budget (3 s): so t is held to
    # the clock time the page reports having played (played_ms), not to the budget.
    s = status_of(browser, f"{url}#play=1&speed=0.25", budget_ms=3000)
    played = s.get("played_ms", 0.0) / 1000.0
    if s["errors"] or not (0.0 < s["time"] <= 0.25 * played + 1e-6):
        fail(f"#play=1&speed=0.25: expected 0 < t <= 0.25 x the {played:.3f} s played, no errors; found {s}")
    print(f"playing at 0.25× for {played:.3f} s of the frame clock (budget 3 s) reached t = {s['time']:.3f} s")

    # Two screenshots of the scene alone: not blank, and different where the bodies moved (the page says where
    # each body is on the screen: the weight at t = 0, gone at 1.2 after the release; the canopy packed at 0, open
    # at 1.2).
    scene = "&clean=1&size=900x460"  # the canvas at the page's top left, of that size in every run
    a = screenshot(browser, f"{url}#t=0{scene}", os.path.join(work, "t0.png"))
    b = screenshot(browser, f"{url}#t=1.2{scene}", os.path.join(work, "t1.2.png"))
    at0 = status_of(browser, f"{url}#t=0{scene}")["screen"]
    at1 = status_of(browser, f"{url}#t=1.2{scene}")["screen"]
    if "weight" not in at0 or "weight" in at1 or "canopy" not in at1:
        fail(f"expected the weight on screen at t = 0 only and the canopy at 1.2; found {at0} and {at1}")
    scale = a.shape[1] / 900.0  # screenshot pixels per CSS pixel
    scene_rows = int(460 * scale)  # the 3-D scene is the top of the page (the bar and the plot below it)
    for name, img in (("t = 0", a), ("t = 1.2", b)):
        scene = img[:scene_rows]
        not_sky = np.any(np.abs(scene - BACKGROUND) > 0.04, axis=2).mean()
        colours = len(np.unique((scene * 255).astype(np.uint8).reshape(-1, 3), axis=0))
        if not_sky < 0.002 or colours < 8:
            fail(f"the scene at {name} is blank: {not_sky:.4%} of its pixels differ from the sky, {colours} colours")
        print(f"scene at {name}: {not_sky:.2%} of the pixels are not sky, {colours} colours")
    diff = np.any(np.abs(a[:scene_rows] - b[:scene_rows]) > 0.04, axis=2)
    if diff.mean() < 0.001:
        fail(f"the scenes at t = 0 and t = 1.2 are the same ({diff.mean():.4%} of the pixels differ)")
    ys, xs = np.nonzero(diff)
    print(f"the scenes differ in {diff.mean():.2%} of the pixels, within x {xs.min()}…{xs.max()}, y {ys.min()}…{ys.max()}")
    for name, (x, y) in (("weight", at0["weight"]), ("canopy", at1["canopy"])):
        cx, cy, r = int(round(x * scale)), int(round(y * scale)), int(round(12 * scale))
        window = np.any(np.abs(a[max(0, cy - r):cy + r, max(0, cx - r):cx + r] -
                               b[max(0, cy - r):cy + r, max(0, cx - r):cx + r]) > 0.04, axis=2)
        if window.mean() < 0.02:
            fail(f"the scenes hardly differ around the {name} at ({x:.0f}, {y:.0f}): {window.mean():.2%} of that window")
        print(f"around the {name} at ({x:.0f}, {y:.0f}) px {window.mean():.0%} of the pixels differ")
    print("PASS")


if __name__ == "__main__":
    main()
