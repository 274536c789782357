#!/usr/bin/env python3
"""The console page's manoeuvre controls and its terrain, in headless Chromium against a sim.

Starts `snake3 run --sim --realtime --http 127.0.0.1:0` with a terrain (a gap and a step down
just ahead of the head), loads the page in one headless Chromium tab (the DevTools client of
test_console_browser.py) and, as an operator would:
- the side view draws the terrain: the floor line broken over the gap (no floor pixels there,
  floor pixels beside it) and the step, the body at its start (the simple backend measures no
  travel);
- Lift head (2 links, the default): the page says what blends in and when, the badge shows
  HEAD LIFTED 2 links and GET /api/state says lifted; Lower head: the badge goes and the state
  says down;
- Cross gap 0.40 m wide: the page shows the 422 with the server's words naming the widest gap;
  an empty or negative width is not sent and says why;
- 390 px wide the page does not scroll sideways;
- SIGKILL of snake3: the manoeuvre buttons are disabled with DISCONNECTED.

Exit 0 passed, 1 failed, 77 skipped (no Chromium). `--screenshot FILE` (1366x930, the head
lifted) and `--phone-screenshot FILE` (390 px wide, the whole page) save PNGs of the page
(docs/console.png and docs/console-phone.png are made with `--set sim.backend=physics`).
"""
import argparse
import base64
import json
import os
import shutil
import signal
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from chromium_devtools import (DevTools, check_phone_width, fail, find_chromium,  # noqa: E402
                               page_targets, start_browser, start_snake3, wait_for)

SKIP = 77
TERRAIN = "terrain=[{gap: {at: 0.05, width: 0.15}}, {step: {at: 0.28, height: -0.03}}]"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--snake3", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--screenshot", help="save a PNG of the page (desktop), the head lifted")
    ap.add_argument("--phone-screenshot", help="save a PNG of the page 390 px wide")
    ap.add_argument("--set", action="append", default=[], help="passed to snake3 run --set")
    ap.add_argument("--window", default="1366,768")
    args = ap.parse_args()
    chromium = find_chromium()
    if not chromium:
        print("SKIP: no chromium (apt-get install chromium)")
        return SKIP

    work = tempfile.mkdtemp(prefix="snake3-maneuver-")
    snake3 = browser = None
    t_start = time.monotonic()
    try:
        # The plain wave over the terrain: with crossing.stride the loop would run the crossing,
        # and a lift is refused (409) while one is under way.
        snake3, port, _ = start_snake3(args, work, args.config, "127.0.0.1:0", "run",
                                       extra=[TERRAIN, "crossing.stride=null"])
        token = open(os.path.join(work, "snake3-console.token")).read().strip()

        def api_state():
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/state", timeout=5) as r:
                return json.load(r)

        browser, devtools_port = start_browser(chromium, work, args.window)
        p = DevTools(wait_for("a page target", lambda: page_targets(devtools_port), 30)[0])
        p.call("Page.enable")
        p.call("Page.navigate", url=f"http://127.0.0.1:{port}/#token={token}")

        def stats():
            v = p.eval("window.snake3 ? JSON.stringify(window.snake3) : null")
            return json.loads(v) if v else None

        def text(eid):
            return p.eval(f"document.getElementById('{eid}').textContent")

        def disabled(eid):
            return p.eval(f"document.getElementById('{eid}').disabled")

        wait_for("gait on the page", lambda: (lambda s: s and s["state"] == "gait" and
                                              s.get("side"))(stats()), 60, step_s=0.3)
        if api_state()["terrain"] != [{"gap": {"at": 0.05, "width": 0.15}},
                                      {"step": {"at": 0.28, "height": -0.03}}]:
            fail("GET /api/state's terrain is not the configuration's: " +
                 json.dumps(api_state()["terrain"]))

        # The terrain drawn: a break in the floor over the gap, floor beside it, the step.
        side = stats()["side"]
        print("side view:", json.dumps({k: side[k] for k in ("placed", "gaps", "steps", "pieces")}))
        if len(side["gaps"]) != 1 or len(side["steps"]) != 1 or side["pieces"] < 3:
            fail("the side view does not draw the gap and the step: " + json.dumps(side))
        # The physics backend measures the CoM (com_x_m places the body), the simple one does not
        # (the body is drawn at its start, the head tip at 0).
        placed = "com_x_m" if "sim.backend=physics" in args.set else "start"
        if side["placed"] != placed or (placed == "start" and abs(side["headD"]) > 1e-9):
            fail(f"the body is not placed by {placed}: " + json.dumps(side))

        def alpha(x, y):  # the canvas' own pixel (its CSS background is not in it)
            return p.eval(f"document.getElementById('side').getContext('2d')"
                          f".getImageData({int(x)}, {int(y)}, 1, 1).data[3]")
        (g0, g1) = side["gaps"][0]
        floor_y = None
        for (a, b, y) in side["floorPx"]:
            if abs(a - g1) < 1.5:  # the piece from the gap's far rim on
                floor_y, mid = y, (a + b) / 2
        if floor_y is None:
            fail("no floor piece begins at the gap's far rim: " + json.dumps(side))
        in_gap = max(alpha((g0 + g1) / 2, floor_y + d) for d in (-1, 0, 1))
        on_floor = max(alpha(mid, floor_y + d) for d in (-1, 0, 1))
        print(f"canvas alpha on the floor line: over the gap {in_gap}, beyond it {on_floor}")
        if in_gap != 0 or on_floor == 0:
            fail(f"the floor line is not broken over the gap (alpha {in_gap} over it, "
                 f"{on_floor} beyond it)")

        # Lift head: the default 2 links; the answer says what blends in and when; the badge and
        # the state say lifted.
        wait_for("Lift head enabled", lambda: not disabled("lift"), 30, step_s=0.2)
        if p.eval("document.getElementById('lift_links').value") != "2":
            fail("Lift head's links default is not 2")
        p.eval("document.getElementById('lift').click()")
        a = wait_for("the lift's answer", lambda: (lambda s: s["lastAnswer"] if s["lastAnswer"] and
                     s["lastAnswer"].startswith("lift head") and "planning" not in
                     s["lastAnswer"] else None)(stats()), 30)
        print("Lift head: " + a)
        if not a.startswith("lift head accepted: 2 links blend in from run time t = "):
            fail("the lift was not accepted: " + a)
        badge = wait_for("the badge HEAD LIFTED 2 links",
                         lambda: (lambda t: t if t.startswith("HEAD LIFTED 2 links") else None)(
                             text("liftstate")), 20, step_s=0.2)
        st = api_state()["head_lift"]
        print(f"badge: {badge}; /api/state head_lift: {json.dumps(st)}")
        if st["state"] != "lifted" or st["links"] != 2:
            fail("/api/state does not say lifted 2 links: " + json.dumps(st))
        if args.screenshot:
            # 1366 px wide and tall enough that the manoeuvre controls are in the picture.
            w = int(args.window.split(",")[0])
            p.call("Emulation.setDeviceMetricsOverride", width=w, height=930, deviceScaleFactor=1,
                   mobile=False)
            time.sleep(3)
            shot = p.call("Page.captureScreenshot", format="png")
            p.call("Emulation.clearDeviceMetricsOverride")
            with open(args.screenshot, "wb") as f:
                f.write(base64.b64decode(shot["data"]))
            print("screenshot: " + args.screenshot)

        # Lower head: accepted, the badge goes, the state says down.
        p.eval("document.getElementById('lower').click()")
        a = wait_for("the lowering's answer", lambda: (lambda s: s["lastAnswer"] if s["lastAnswer"]
                     and s["lastAnswer"].startswith("lower head") and "planning" not in
                     s["lastAnswer"] else None)(stats()), 30)
        print("Lower head: " + a)
        if not a.startswith("lower head accepted: the head blends back into the wave"):
            fail("the lowering was not accepted: " + a)
        wait_for("the lift badge gone", lambda: p.eval(
            "document.getElementById('liftstate').hidden"), 20, step_s=0.2)
        st = api_state()["head_lift"]
        if st["state"] != "down":
            fail("/api/state does not say down after the lowering: " + json.dumps(st))
        print("lowered: /api/state head_lift " + json.dumps(st))

        # Cross gap too wide: the 422 in the server's words, naming the widest gap.
        for value, says in (("", "empty"), ("-0.1", "must be above 0 m")):
            p.eval(f"document.getElementById('gap_width').value = '{value}';"
                   "document.getElementById('gap').click()")
            a = stats()["lastAnswer"]
            print(f"Cross gap width '{value}': " + a)
            if "not sent" not in a or says not in a:
                fail(f"a width of '{value}' is not explained: " + a)
        p.eval("document.getElementById('gap_width').value = '0.4';"
               "document.getElementById('gap').click()")
        a = wait_for("the crossing's answer", lambda: (lambda s: s["lastAnswer"] if s["lastAnswer"]
                     and s["lastAnswer"].startswith("cross gap (") else None)(stats()), 60)
        print("Cross gap 0.4 m: " + a)
        if not a.startswith("cross gap (422) ") or "refused by the planner" not in a or \
                "the widest gap this body crosses within the limits is 0.29" not in a:
            fail("the too-wide gap's 422 does not name the widest gap: " + a)

        # 390 px wide: no sideways scroll.
        check_phone_width(p, args.phone_screenshot)

        # A dead run: the manoeuvre buttons go with DISCONNECTED.
        snake3.send_signal(signal.SIGKILL)
        snake3.wait()
        wait_for("DISCONNECTED", lambda: stats()["state"] == "disconnected", 10)
        for b in ("lift", "lower", "gap", "step"):
            if not disabled(b):
                fail(f"#{b} is enabled on a dead run")
        print(f"PASS in {time.monotonic() - t_start:.0f} s: terrain drawn, lift and lower with "
              "the badge and the state, the too-wide gap's 422 named, disabled when disconnected")
        return 0
    finally:
        for proc in (browser, snake3):
            if proc and proc.poll() is None:
                proc.send_signal(signal.SIGKILL)
                proc.wait()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
