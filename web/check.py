#!/usr/bin/env python3
"""Drives the sandbox's page in headless Chromium through chromedriver (plain WebDriver over
HTTP, no packages beyond Python's own): waits until steps run, reads the page's #status, drags
the pointer to pour, dig and make rock, undoes and redoes, saves (a download) and loads the
download back through the page's file input, takes a screenshot, drops a source and drags a
body, and reports what it read. Exit status 1 when the page fails its checks. Usage: check.py
URL [--seconds N] [--screenshot OUT.png].

LOAM_CHROME_ARGS adds flags for Chromium, LOAM_CHROMEDRIVER_ARGS for chromedriver (such as
`--enable-chrome-logs --log-path=F`, whose log holds Chromium's GPU process messages)."""

import argparse
import base64
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Driver:
    def __init__(self, chromedriver, args):
        self.port = free_port()
        extra = os.environ.get("LOAM_CHROMEDRIVER_ARGS", "").split()
        self.proc = subprocess.Popen([chromedriver, f"--port={self.port}", *extra], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.base = f"http://127.0.0.1:{self.port}"
        for _ in range(100):
            try:
                self.call("GET", "/status")
                break
            except OSError:
                time.sleep(0.1)
        caps = {"capabilities": {"alwaysMatch": {"browserName": "chrome", "goog:chromeOptions": {"args": args}, "goog:loggingPrefs": {"browser": "ALL"}}}}
        self.session = self.call("POST", "/session", caps)["value"]["sessionId"]

    def call(self, method, path, body=None):
        data = json.dumps(body).encode() if body is not None else None
        req = urllib.request.Request(self.base + path, data=data, method=method, headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=120) as r:
            return json.loads(r.read())

    def s(self, method, path, body=None):
        return self.call(method, f"/session/{self.session}{path}", body)

    def script(self, js, *args):
        return self.s("POST", "/execute/sync", {"script": js, "args": list(args)})["value"]

    def script_async(self, js, *args):
        return self.s("POST", "/execute/async", {"script": js, "args": list(args)})["value"]

    def actions(self, actions):
        self.s("POST", "/actions", {"actions": actions})

    def quit(self):
        try:
            self.s("DELETE", "")
        finally:
            self.proc.terminate()


def status(d):
    text = d.script("const e = document.getElementById('status'); return e ? e.textContent : '';")
    fields = dict(kv.split("=", 1) for kv in text.split(" | ") if "=" in kv)
    return text, fields


def key(d, k):
    d.actions([{"type": "key", "id": "kb", "actions": [{"type": "keyDown", "value": k}, {"type": "keyUp", "value": k}]}])


CONTROL = "\ue009"


def ctrl(d, k):
    """Ctrl+k (undo, redo, save)."""
    d.actions([{"type": "key", "id": "kb", "actions": [{"type": "keyDown", "value": CONTROL}, {"type": "keyDown", "value": k}, {"type": "keyUp", "value": k}, {"type": "keyUp", "value": CONTROL}]}])


def wait_for(d, ok, seconds=15):
    """Polls #status until ok(fields) holds; returns whether it did, and the last text and fields."""
    end = time.time() + seconds
    while True:
        text, f = status(d)
        if ok(f) or time.time() > end:
            return ok(f), text, f
        time.sleep(0.25)


def units(f):
    return int(f.get("units", "-1"))


def wait_for_file(folder, suffix, seconds=15):
    """The first file in `folder` ending in `suffix`, once the browser has finished writing it."""
    end = time.time() + seconds
    while time.time() < end:
        done = [n for n in os.listdir(folder) if n.endswith(suffix)]
        if done:
            return os.path.join(folder, done[0])
        time.sleep(0.25)
    return None


def drag(d, x0, y0, x1, y1, ms):
    moves = [{"type": "pointerMove", "x": x0, "y": y0, "duration": 0}, {"type": "pointerDown", "button": 0}]
    steps = max(1, ms // 100)
    for i in range(1, steps + 1):
        t = i / steps
        moves.append({"type": "pointerMove", "x": int(x0 + (x1 - x0) * t), "y": int(y0 + (y1 - y0) * t), "duration": 100})
    moves.append({"type": "pointerUp", "button": 0})
    d.actions([{"type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"}, "actions": moves}])


def use_tool(d, tool_key, start, end, ms, settle):
    """Picks a tool by its key, drags from `start` to `end` over `ms`, waits `settle` seconds;
    returns the mass then and the status (its text and fields)."""
    key(d, tool_key)
    drag(d, *start, *end, ms)
    time.sleep(settle)
    text, f = status(d)
    return float(f.get("mass", 0)), (text, f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("--seconds", type=float, default=20)
    ap.add_argument("--screenshot")
    a = ap.parse_args()
    chromedriver = os.environ.get("CHROMEDRIVER") or shutil.which("chromedriver")
    # WebGPU on SwiftShader needs --enable-unsafe-webgpu; a canvas presents its frames only with
    # the compositor on Vulkan too (without these three flags the device is lost at the first).
    args = ["--headless=new", "--no-sandbox", "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-angle=vulkan", "--use-vulkan=swiftshader", "--disable-dev-shm-usage", "--window-size=1280,800"]
    args += os.environ.get("LOAM_CHROME_ARGS", "").split()
    d = Driver(chromedriver, args)
    failures = []
    downloads = tempfile.mkdtemp(prefix="loam-web-downloads-")
    try:
        # Saves and screenshots are downloads: into a folder of our own.
        d.s("POST", "/goog/cdp/execute", {"cmd": "Browser.setDownloadBehavior", "params": {"behavior": "allow", "downloadPath": downloads}})
        d.s("POST", "/url", {"url": a.url})
        t0 = time.time()
        text, f = status(d)
        while time.time() - t0 < 60 and int(f.get("steps", "0")) < 10:
            if text.startswith("error"):
                break
            time.sleep(0.5)
            text, f = status(d)
        print(f"web: after {time.time() - t0:.1f} s: {text}")
        if text.startswith("error") or int(f.get("steps", "0")) < 10:
            failures.append(f"no steps ran: {text!r}")
        else:
            samples = []
            end = time.time() + a.seconds
            while time.time() < end:
                time.sleep(1.0)
                text, f = status(d)
                samples.append(f)
            print(f"web: running: {text}")
            rates = sorted(float(s.get("steps/s", 0)) for s in samples)
            fps = sorted(float(s.get("fps", 0)) for s in samples)
            print(f"web: steps/s median {rates[len(rates) // 2]:.1f} (range {rates[0]:.1f}-{rates[-1]:.1f}), fps median {fps[len(fps) // 2]:.1f} ({fps[0]:.1f}-{fps[-1]:.1f})")
            drifts = {s.get("drift") for s in samples}
            if drifts != {"0"}:
                failures.append(f"mass drift {drifts}")
            # Pour (tool 2), dig (tool 3), a source (tool 5, a click), then a ball body (tool 6)
            # dragged through the sand: drags over the middle of the picture.
            before = float(f.get("mass", 0))
            poured, _ = use_tool(d, "2", (700, 420), (800, 440), 2500, 2.0)
            dug, _ = use_tool(d, "3", (700, 440), (800, 460), 2500, 2.0)
            print(f"web: mass {before:.3f} -> poured {poured:.3f} -> dug {dug:.3f}")
            failures += keeping(d, downloads)
            kept = float(status(d)[1].get("mass", 0))
            sourced, _ = use_tool(d, "5", (760, 400), (760, 400), 100, 3.0)
            _, (text, f) = use_tool(d, "6", (650, 470), (850, 470), 3000, 2.0)
            print(f"web: a source: mass {kept:.3f} -> {sourced:.3f}; after a body dragged: {text}")
            if not poured > before:
                failures.append("pouring added no sand")
            if not dug < poured:
                failures.append("digging took no sand")
            if not sourced > kept:
                failures.append("the source poured nothing")
            if f.get("drift") != "0" or text.startswith("error"):
                failures.append(f"drift {f.get('drift')} after the tools ({text})")
        if a.screenshot:
            png = d.s("GET", "/screenshot")["value"]
            with open(a.screenshot, "wb") as out:
                out.write(base64.b64decode(png))
        try:
            for entry in d.s("POST", "/se/log", {"type": "browser"})["value"]:
                if entry["level"] in ("SEVERE", "WARNING") and "favicon" not in entry["message"]:
                    print(f"web: console: {entry['level']}: {entry['message'][:400]}")
        except OSError as e:
            print(f"web: no console log: {e}")
    finally:
        d.quit()
        shutil.rmtree(downloads, ignore_errors=True)
    if failures:
        print("web: FAILED: " + "; ".join(failures))
        sys.exit(1)
    print("web: the page steps, pours, digs, undoes and redoes, makes rock, saves and loads, takes a screenshot, drops a source and drags a body with drift 0")


def wait_for_steps(d, seconds=60):
    ok, text, f = wait_for(d, lambda f: int(f.get("steps", "0")) >= 3, seconds)
    return ok, text


def restore(d, saved, saved_units):
    """A page that finds an autosave in the browser's storage offers it, and Enter restores it:
    the world saved is kept there as the autosave (one character a byte), the page opened
    again. Returns the failures."""
    if saved is None:
        return ["no world file to keep as the autosave"]
    with open(saved, "rb") as f:
        text = "".join(map(chr, f.read()))
    d.script("localStorage.setItem('loam.autosave', arguments[0]); localStorage.setItem('loam.autosave.at', String(Date.now() - 5000));", text)
    d.s("POST", "/refresh", {})
    ok, text = wait_for_steps(d)
    if not ok:
        return [f"the page did not start again: {text}"]
    key(d, "\ue007")  # Enter
    ok, text, f = wait_for(d, lambda f: f.get("message", "").startswith("loaded") and units(f) == saved_units, 30)
    print(f"web: autosave restored after the page was opened again: {units(f)} units ({f.get('message')})")
    return [] if ok else [f"the autosave was not restored: {text}"]


def keeping(d, downloads):
    """Undo and redo, the Rock tool, Save (a download) and Load (a file given to the page's
    input), a screenshot: each exact to the mass unit. Returns the failures."""
    failures = []
    _, f = status(d)
    # After the pour (tool 2) and the dig (tool 3): undo twice, redo once.
    after_dig = units(f)
    ctrl(d, "z")
    ok1, _, f = wait_for(d, lambda f: units(f) != after_dig and f.get("undo") == "1")
    after_pour = units(f)
    ctrl(d, "z")
    ok2, _, f = wait_for(d, lambda f: f.get("undo") == "0")
    start = units(f)
    ctrl(d, "y")
    ok3, text, f = wait_for(d, lambda f: units(f) == after_pour)
    print(f"web: undo: {after_dig} -> {after_pour} -> {start} units, redo -> {units(f)} ({f.get('message')})")
    if not (ok1 and ok2 and ok3 and start < after_pour and after_dig < after_pour):
        failures.append(f"undo and redo did not give the worlds back ({after_dig}, {after_pour}, {start}, {units(f)}): {text}")
    # Rock (tool 4) painted over the sand pushes it up: the rock grows, the mass stays.
    rock_before = int(f.get("rock", "0"))
    key(d, "4")
    drag(d, 700, 430, 800, 450, 1500)
    ok, text, f = wait_for(d, lambda f: int(f.get("rock", "0")) > rock_before)
    print(f"web: rock: {rock_before} -> {f.get('rock')} triangles, {after_pour} -> {units(f)} units")
    if not ok or units(f) != after_pour or f.get("drift") != "0":
        failures.append(f"the Rock tool made no rock or moved the mass: {text}")
    ctrl(d, "z")
    ok, text, f = wait_for(d, lambda f: int(f.get("rock", "-1")) == rock_before)
    if not ok:
        failures.append(f"undo left the rock: {text}")
    # Save (Ctrl+S) downloads the world; dig; Load the download: the mass saved comes back.
    saved_units = units(f)
    ctrl(d, "s")
    saved = wait_for_file(downloads, ".loam")
    dug, _ = use_tool(d, "3", (700, 440), (800, 460), 1500, 1.0)
    _, f = status(d)
    if saved is None:
        failures.append("Save downloaded no world file")
    else:
        element = d.s("POST", "/element", {"using": "css selector", "value": "#loam-load"})["value"]
        d.s("POST", f"/element/{list(element.values())[0]}/value", {"text": saved})
        ok, text, f2 = wait_for(d, lambda f: f.get("message", "").startswith("loaded") and units(f) == saved_units)
        print(f"web: saved {os.path.basename(saved)} ({os.path.getsize(saved)} bytes) at {saved_units} units, dug to {units(f)}, loaded: {units(f2)} ({f2.get('message')})")
        if not ok or units(f) >= saved_units:
            failures.append(f"the world saved did not load back: {text}")
    failures += restore(d, saved, saved_units)
    key(d, "\ue03c")  # F12
    shot = wait_for_file(downloads, ".png")
    print(f"web: screenshot: {os.path.basename(shot) if shot else 'none'} ({os.path.getsize(shot) if shot else 0} bytes)")
    if shot is None or os.path.getsize(shot) < 1000:
        failures.append("the screenshot was not downloaded")
    _, text, f = wait_for(d, lambda f: True)
    if f.get("drift") != "0":
        failures.append(f"drift {f.get('drift')} after undo, rock, save and load ({text})")
    return failures


if __name__ == "__main__":
    main()
