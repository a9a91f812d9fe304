#!/usr/bin/python3
"""The page of `quadnav view` in headless Chromium (issue 17 item 4; docs/view.md, "The test").

Usage: /usr/bin/python3 tests/apps/view_browser_test.py --quadnav BUILD/apps/quadnav/quadnav --work DIR
                        [--chromium /usr/bin/chromium] [--keep]

Simulates a 6-s flight, estimates it with the full filter, writes DIR/view.html with `quadnav view`
and opens it in headless Chromium (Debian's package) as file://.../view.html#t=5.0, driven over the
DevTools protocol on a pipe (--remote-debugging-pipe: NUL-separated JSON on fds 3 and 4, standard
library only). Every http(s)/ws(s) URL is blocked, and any request but the page itself and the blob
of its own inlined three.js fails the test. It checks:
  - no console error, no uncaught exception, no browser log entry of level error;
  - the page put its slider at the frame of t = 5.0 (data-t) and drew the vehicle at the estimate.csv
    row of that time (data-vehicle-ned, to 1e-4 m);
  - the vehicle's centre is where the log says on the screen: the log's position, mapped to the
    world as (x, -z, y) (up is up) and projected with the page's camera (data-view-projection), is
    within 1.5 px of where the page says it drew it, and the screenshot's pixels there have the
    vehicle's colour, while a point 0.5 m beside it does not;
  - after location.hash = '#t=2.0' the page shows the frame of t = 2.0.
The screenshot is DIR/view_t5.png. Exit 0 when every check passed, 1 otherwise.
"""

import argparse
import base64
import csv
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

WIDTH, HEIGHT = 1280, 800
SHORT_FLIGHT = """duration_s: 6.0
trajectory:
  waypoints:
    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -1.0}
    - {t_s: 3.0, x_m: 2.4, y_m: 2.0, z_m: -1.5}
    - {t_s: 6.0, x_m: 2.0, y_m: 2.8, z_m: -1.2}
"""


class Failed(Exception):
    pass


class Checks:
    def __init__(self):
        self.passed = 0
        self.failed = 0

    def check(self, ok, what):
        print(("ok:     " if ok else "FAILED: ") + what, flush=True)
        if ok:
            self.passed += 1
        else:
            self.failed += 1
        return ok


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        raise Failed(f"{' '.join(cmd)}: exit {r.returncode}\n{r.stdout}")
    return r.stdout


class Browser:
    """Headless Chromium driven over --remote-debugging-pipe (fd 3: commands in, fd 4: replies out)."""

    def __init__(self, exe, log_path):
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()
        self.profile = tempfile.mkdtemp(prefix="quadnav-view-chromium-")

        def child_fds():  # the browser reads fd 3 and writes fd 4
            a, b = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        args = [exe, "--headless", "--remote-debugging-pipe", f"--user-data-dir={self.profile}",
                "--no-sandbox", "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                # WebGL on the CPU, in the browser's process (a GPU process took 2 s more to start)
                "--use-gl=angle", "--use-angle=swiftshader-webgl", "--enable-unsafe-swiftshader", "--in-process-gpu",
                "--host-resolver-rules=MAP * ~NOTFOUND", "--mute-audio",
                f"--window-size={WIDTH},{HEIGHT}", "about:blank"]
        # TMPDIR inside the profile: the browser's singleton socket goes with the profile when it is removed.
        env = dict(os.environ, TMPDIR=self.profile)
        with open(log_path, "w") as log:
            self.proc = subprocess.Popen(args, preexec_fn=child_fds, close_fds=False, stdin=subprocess.DEVNULL,
                                         stdout=log, stderr=log, env=env)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buf = b""
        self._id = 0
        self.events = []

    def _message(self, deadline):
        while b"\0" not in self._buf:
            if time.monotonic() > deadline:
                raise Failed("the browser did not answer in time")
            chunk = os.read(self._from_browser, 1 << 16)
            if not chunk:
                raise Failed("the browser closed its pipe (see chromium.log)")
            self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def send(self, method, params=None, session=None, timeout=20.0):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_browser, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._message(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise Failed(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def close(self):
        # Browser.close took 3 s; the profile is a temporary directory, so the process is just ended.
        self.proc.terminate()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for fd in (self._to_browser, self._from_browser):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self.profile, ignore_errors=True)


def png_pixels(data):
    """(width, height, rows of (r, g, b)) of an 8-bit RGB or RGBA PNG (the screenshots'), standard library only."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise Failed("the screenshot is not a PNG")
    pos, idat, width = 8, b"", 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", chunk[:10])
            if depth != 8 or colour not in (2, 6):
                raise Failed(f"unexpected PNG format (depth {depth}, colour type {colour})")
            bpp = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * bpp
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * bpp:x * bpp + 3]) for x in range(width)])
        prev = line
    return width, height, rows


def project(vp, ned, rect):
    """Screen position (CSS px) of a NED point: the world is (x, -z, y); vp is column-major 4x4."""
    w = (ned[0], -ned[2], ned[1], 1.0)
    clip = [sum(vp[col * 4 + row] * w[col] for col in range(4)) for row in range(4)]
    ndc_x, ndc_y = clip[0] / clip[3], clip[1] / clip[3]
    left, top, width, height = rect
    return left + (ndc_x + 1) / 2 * width, top + (1 - ndc_y) / 2 * height


def colour_share(browser, session, centre, half, colour, tol=32):
    """The share of the (2 half + 1)^2 screenshot pixels around centre within tol (per channel) of colour."""
    x0, y0 = round(centre[0]) - half, round(centre[1]) - half
    shot = browser.send("Page.captureScreenshot", {"format": "png", "clip": {
        "x": x0, "y": y0, "width": 2 * half + 1, "height": 2 * half + 1, "scale": 1}}, session)
    _, _, rows = png_pixels(base64.b64decode(shot["data"]))
    pixels = [p for row in rows for p in row]
    near = [p for p in pixels if all(abs(p[k] - colour[k]) <= tol for k in range(3))]
    return len(near) / len(pixels)


def estimate_row_at(path, t):
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if abs(float(row["t_s"]) - t) < 1e-6:
                return [float(row["x_m"]), float(row["y_m"]), float(row["z_m"])]
    raise Failed(f"{path}: no row at t = {t}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quadnav", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    ap.add_argument("--keep", action="store_true", help="keep the simulated run (the screenshot is always kept)")
    a = ap.parse_args()
    if not os.access(a.chromium, os.X_OK):
        print(f"view_browser_test: {a.chromium} not found: install Debian's chromium (scripts/setup)", file=sys.stderr)
        return 1
    started = time.monotonic()
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)
    run_dir = os.path.join(work, "run")
    shutil.rmtree(run_dir, ignore_errors=True)
    os.makedirs(run_dir)
    with open(os.path.join(run_dir, "flight.yaml"), "w") as f:
        f.write(SHORT_FLIGHT)
    sim = os.path.join(run_dir, "sim")
    run([a.quadnav, "-q", "simulate", os.path.join(run_dir, "flight.yaml"), "--out", sim])
    run([a.quadnav, "-q", "estimate", os.path.join(sim, "sensors.csv"), "--filter", "full", "--out",
         os.path.join(sim, "full")])
    page = os.path.join(work, "view.html")
    print(run([a.quadnav, "view", os.path.join(sim, "full"), "--out", page]).strip())
    print(f"page: {page} ({os.path.getsize(page) / 1024:.0f} kB); quadnav runs took {time.monotonic() - started:.1f} s")

    checks = Checks()
    browser = Browser(a.chromium, os.path.join(work, "chromium.log"))
    try:
        target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        s = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Page", "Network"):
            browser.send(f"{domain}.enable", session=s)
        browser.send("Network.setBlockedURLs", {"urls": ["http://*", "https://*", "ws://*", "wss://*"]}, s)
        browser.send("Emulation.setDeviceMetricsOverride",
                     {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False}, s)
        url = "file://" + page + "#t=5.0"
        browser.send("Page.navigate", {"url": url}, s)

        def attr(name):
            r = browser.send("Runtime.evaluate", {"expression": f"document.body && document.body.dataset.{name}",
                                                  "returnByValue": True}, s)
            return r["result"].get("value")

        deadline = time.monotonic() + 20
        while attr("ready") != "1":
            if time.monotonic() > deadline:
                raise Failed("the page did not set data-ready within 20 s")
            time.sleep(0.05)
        print(f"page ready after {time.monotonic() - started:.1f} s")

        checks.check(attr("webgl") == "1", "the page has its 3-D view (WebGL)")
        t = float(attr("t"))
        checks.check(abs(t - 5.0) <= 0.03, f"#t=5.0 put the page at the frame of t = {t} s")
        want = estimate_row_at(os.path.join(sim, "full", "estimate.csv"), t)
        drawn = [float(v) for v in attr("vehicleNed").split(",")]
        checks.check(max(abs(drawn[k] - want[k]) for k in range(3)) <= 1e-4,
                     f"the vehicle is drawn at the estimate's row of t = {t} s: {drawn} vs {want}")
        vp = [float(v) for v in attr("viewProjection").split(",")]
        rect = [float(v) for v in attr("canvasRect").split(",")]
        expected = project(vp, want, rect)
        said = [float(v) for v in attr("vehiclePx").split(",")]
        checks.check(abs(expected[0] - said[0]) <= 1.5 and abs(expected[1] - said[1]) <= 1.5,
                     f"the log's position projects to ({expected[0]:.1f}, {expected[1]:.1f}) px, the page's vehicle "
                     f"to ({said[0]:.1f}, {said[1]:.1f})")
        inside = rect[0] <= expected[0] < rect[0] + rect[2] and rect[1] <= expected[1] < rect[1] + rect[3]
        # The boxes drawn over the 3-D view (legend, readout, close-up, hint) must not hide that point.
        boxes = browser.send("Runtime.evaluate", {"expression": "JSON.stringify(['legend', 'readout', 'inset', 'hint']"
                             ".map(id => { const r = document.getElementById(id).getBoundingClientRect(); "
                             "return [id, r.left, r.top, r.width, r.height]; }))", "returnByValue": True}, s)
        covered = [b[0] for b in json.loads(boxes["result"]["value"])
                   if b[1] - 3 <= expected[0] < b[1] + b[3] + 3 and b[2] - 3 <= expected[1] < b[2] + b[4] + 3]
        checks.check(inside and not covered, f"the vehicle is inside the 3-D view, under none of its boxes {covered}")
        shot = browser.send("Page.captureScreenshot", {"format": "png"}, s)
        screenshot = os.path.join(work, "view_t5.png")
        with open(screenshot, "wb") as f:
            f.write(base64.b64decode(shot["data"]))
        colour = tuple(int(attr("vehicleColor")[k:k + 2], 16) for k in (1, 3, 5))
        share = colour_share(browser, s, expected, 2, colour)
        checks.check(share >= 0.8, f"the screenshot has the vehicle's colour {attr('vehicleColor')} at the log's "
                     f"position ({share:.0%} of the 5 x 5 pixels there)")
        beside = project(vp, [want[0] + 0.5, want[1], want[2]], rect)
        share_beside = colour_share(browser, s, beside, 2, colour)
        checks.check(share_beside <= 0.05, f"... and not 0.5 m north of it ({share_beside:.0%})")

        browser.send("Runtime.evaluate", {"expression": "location.hash = '#t=2.0'"}, s)
        deadline = time.monotonic() + 5
        while abs(float(attr("t")) - 2.0) > 0.03 and time.monotonic() < deadline:
            time.sleep(0.05)
        t2 = float(attr("t"))
        want2 = estimate_row_at(os.path.join(sim, "full", "estimate.csv"), t2)
        drawn2 = [float(v) for v in attr("vehicleNed").split(",")]
        checks.check(abs(t2 - 2.0) <= 0.03 and max(abs(drawn2[k] - want2[k]) for k in range(3)) <= 1e-4,
                     f"#t=2.0 moves the vehicle to the row of t = {t2} s")

        # The slider and the play button.
        browser.send("Runtime.evaluate", {"expression": "const s = document.getElementById('slider'); s.value = '25'; "
                                          "s.dispatchEvent(new Event('input'))"}, s)
        frame25, t25 = attr("frame"), float(attr("t"))
        browser.send("Runtime.evaluate", {"expression": "document.getElementById('play').click()"}, s)
        played_from = time.monotonic()
        while float(attr("t")) < t25 + 0.15 and time.monotonic() < played_from + 3:
            time.sleep(0.05)
        browser.send("Runtime.evaluate", {"expression": "document.getElementById('play').click()"}, s)
        t_played, wall = float(attr("t")), time.monotonic() - played_from
        checks.check(frame25 == "25", f"the slider moves the page to its frame ({frame25})")
        checks.check(t_played > t25 + 0.15, f"play runs the log's time on: from t = {t25} s to {t_played} s in {wall:.1f} s")

        errors = []
        requests = []
        for e in browser.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                errors.append("console." + p["type"] + ": " + " ".join(str(x.get("value", x.get("description")))
                                                                     for x in p.get("args", [])))
            elif m == "Runtime.exceptionThrown":
                errors.append("exception: " + json.dumps(p.get("exceptionDetails", {}))[:400])
            elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                errors.append("log: " + p["entry"].get("text", ""))
            elif m == "Network.requestWillBeSent":
                requests.append(p["request"]["url"])
            elif m == "Runtime.consoleAPICalled" and p.get("type") == "warning":
                print("page warning: " + " ".join(str(x.get("value")) for x in p.get("args", [])))
        checks.check(not errors, "no console error or exception" + "".join("\n    " + x for x in errors))
        foreign = [u for u in requests if not (u.startswith("file://" + page) or u.startswith("blob:"))]
        checks.check(not foreign, f"no request but the page and its blob ({len(requests)} requests)"
                     + "".join("\n    " + u for u in foreign))
        print(f"screenshot: {screenshot}")
    finally:
        browser.close()
        if not a.keep:
            shutil.rmtree(run_dir, ignore_errors=True)
    print(f"view_browser_test: {time.monotonic() - started:.1f} s")
    print(f"{checks.passed} passed, {checks.failed} failed")
    return 0 if checks.failed == 0 else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Failed as e:
        print(f"view_browser_test: FAILED: {e}", file=sys.stderr)
        sys.exit(1)
