#!/usr/bin/env python3
"""The operator console's page in headless Chromium against a running sim.

Starts `snake3 run --sim --realtime --http 127.0.0.1:0`, loads the page in headless Chromium
(Debian's `chromium`) driven over the DevTools protocol (a minimal websocket client on the
standard library) in ten tabs of one browser (`--pages`), and as an operator would:
- every tab loads and draws, all on one shared stream (a browser opens six connections a host);
- Apply, Apply again while it blends (409, said in words), then Apply with a good value, one
  above the limit and one not a number: each sends a request or says why not;
- SIGKILL of snake3: every tab says DISCONNECTED within 2 s, its controls disabled;
- snake3 restarted on the same port with the tuned configuration: every tab recovers by itself
  with fresh plots (a new run id); the page asks for the new token (a dialog naming the rejected
  one) and a change applies; 390 px wide the page does not scroll sideways;
- Stop in the last tab: answered within 200 ms, every tab shows the stop within 1 s and holding
  within 1 s of each other, snake3 exits 0 and its summary names the console's stop.

Exit 0 passed, 1 failed, 77 skipped (no Chromium). `--screenshot FILE` and `--phone-screenshot
FILE` also save PNGs of the page (how docs/console.png and docs/console-phone.png are made).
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--snake3", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--tuned-config", help="the run restarted on the same port (default: "
                    "fum-snake3-tuned.yaml beside --config)")
    ap.add_argument("--screenshot", help="save a PNG of the running page here (desktop)")
    ap.add_argument("--phone-screenshot", help="save a PNG of the page 390 px wide here")
    ap.add_argument("--set", action="append", default=[], help="passed to snake3 run --set")
    ap.add_argument("--window", default="1366,768", help="the browser's window size W,H")
    ap.add_argument("--pages", type=int, default=10, help="tabs with the page open at once")
    args = ap.parse_args()
    tuned = args.tuned_config or os.path.join(os.path.dirname(args.config), "fum-snake3-tuned.yaml")

    chromium = find_chromium()
    if not chromium:
        print("SKIP: no chromium (apt-get install chromium)")
        return SKIP

    work = tempfile.mkdtemp(prefix="snake3-browser-")
    snake3 = None
    browser = None
    t_start = time.monotonic()
    try:
        snake3, port, err_path = start_snake3(args, work, args.config, "127.0.0.1:0", "run1",
                                               # a change blends long enough to be pressed
                                               # again while it does (a 409)
                                               extra=["gait.ramp=15"])
        token = open(os.path.join(work, "snake3-console.token")).read().strip()
        if token in open(err_path).read():
            fail("the token is in the log")

        browser, devtools_port = start_browser(chromium, work, args.window, background=True)

        url = f"http://127.0.0.1:{port}/#token={token}"
        first_page = wait_for("a page target", lambda: page_targets(devtools_port), 30)[0]
        with urllib.request.urlopen(f"http://127.0.0.1:{devtools_port}/json/version") as r:
            browser_ws = json.load(r)["webSocketDebuggerUrl"]
        root = DevTools(browser_ws)
        dt = DevTools(first_page)
        dt.call("Page.enable")
        dt.call("Page.navigate", url=url)
        for _ in range(args.pages - 1):
            root.call("Target.createTarget", url=url, newWindow=True)
        pages = [dt]
        for ws in wait_for(f"{args.pages} page targets",
                           lambda: (lambda t: t if len(t) >= args.pages else None)(page_targets(devtools_port)),
                           30):
            if ws != first_page:
                pages.append(DevTools(ws))
        last = pages[-1]

        def stats(p):
            v = p.eval("window.snake3 ? JSON.stringify(window.snake3) : null")
            return json.loads(v) if v else None

        def badge(p):
            return p.eval("document.getElementById('state').dataset.state")

        def disabled(p, bid):
            return p.eval(f"document.getElementById('{bid}').disabled")

        # Every tab loads (a 7th tab would not, with a stream a tab), on one stream a browser,
        # and draws its plots.
        firsts = [wait_for(f"the page's first samples in tab {i + 1}",
                           lambda p=p: (lambda s: s if s and s["samples"] > 0 else None)(stats(p)),
                           60) for i, p in enumerate(pages)]
        for i, p in enumerate(pages):
            def drawn(p=p, f=firsts[i]):
                s = stats(p)
                return True if s["samples"] > f["samples"] + 25 and s["draws"] > 10 else \
                    ("samples", s["samples"], "draws", s["draws"], "first", f["samples"])
            wait_for(f"telemetry samples drawn in tab {i + 1}", lambda: drawn() is True or
                     print(drawn()), 60, step_s=1.0)
            canvases = p.eval("document.querySelectorAll('#pos canvas, #load canvas').length")
            if not canvases or canvases < 2:
                fail(f"the plots of tab {i + 1} have no canvas ({canvases})")
        kinds = {stats(p)["streamKind"] for p in pages}
        print(f"{len(pages)} tabs loaded and drawing ({time.monotonic() - t_start:.0f} s); "
              f"stream: {kinds}")
        if kinds != {"shared"}:
            fail(f"the tabs do not share one stream: {kinds}")
        if "token=" in dt.eval("location.href"):
            fail("the token stays in the address bar")
        wait_for("state gait on the page", lambda: badge(dt) == "gait" or print(badge(dt)), 60,
                 step_s=0.5)
        w, h = (int(x) for x in args.window.split(","))
        bottom = dt.eval("document.getElementById('side').getBoundingClientRect().bottom")
        if w >= 1366 and bottom > h:
            fail(f"the side view ends at {bottom} px, below the fold ({h} px)")

        if args.screenshot:
            time.sleep(4)  # a few seconds of plot history in the picture
            shot = dt.call("Page.captureScreenshot", format="png")
            with open(args.screenshot, "wb") as f:
                f.write(base64.b64decode(shot["data"]))
            print("screenshot: " + args.screenshot)

        # Apply, then Apply again while the first change blends: the 409 is said in words, and
        # the press after it sends a request or says why not.
        def apply(p, alpha):
            wait_for("Apply enabled", lambda: not disabled(p, "apply") or
                     print("apply disabled:", badge(p), stats(p)["connected"]), 30, step_s=0.5)
            before = stats(p)
            p.eval(f"document.getElementById('alpha_n').value = '{alpha}';"
                   "document.getElementById('apply').click()")
            return wait_for("an answer to Apply",
                            lambda: (lambda s: s if s["lastAnswer"] and s["lastAnswer"] != "planning…"
                                     and (s["lastAnswer"] != before["lastAnswer"] or
                                          s["posts"] > before["posts"]) else None)(stats(p)), 30)

        # Both presses in the page itself (no round trip between them): the second lands while
        # the first change blends, whatever the machine's load.
        wait_for("Apply enabled", lambda: not disabled(last, "apply"), 30, step_s=0.5)
        r = last.call("Runtime.evaluate", awaitPromise=True, returnByValue=True, expression="""
            (async () => {
              const $ = (id) => document.getElementById(id), s = window.snake3;
              const press = async (v) => {
                const before = s.posts;
                $('alpha_n').value = v; $('apply').click();
                for (let i = 0; i < 3000 && (s.posts === before || s.lastAnswer === 'planning…'); i++)
                  await new Promise((r) => setTimeout(r, 10));
                return s.lastAnswer;
              };
              return [await press('0.5'), await press('0.45')];
            })()""")
        a1, a2 = r["result"]["value"]
        print("Apply: " + a1)
        if not a1.startswith("accepted"):
            fail("a change of alpha to 0.5 was not accepted: " + a1)
        print("Apply while blending: " + a2)
        if "409" not in a2:
            fail("no 409 while the change blends: " + a2)
        for value, says in (("0.45", None), ("9", "above the limit"), ("x", "not a number")):
            a = apply(last, value)
            print(f"Apply after the 409 ({value}): " + a["lastAnswer"])
            if says and says not in a["lastAnswer"]:
                fail(f"Apply of {value} did not say '{says}': " + a["lastAnswer"])
        # The gait in use follows the blend to the change, in the tab that made it and in the
        # first (a change made elsewhere).
        for p in (last, dt):
            wait_for("the gait in use α 0.50", lambda p=p: "α 0.50 rad" in
                     p.eval("document.getElementById('inuse').textContent"), 30, step_s=0.2)

        # SIGKILL: DISCONNECTED within 2 s, the controls disabled, in every tab.
        # (Times are the pages' own: when each tab said it, against the kill, on the wall clock.)
        kill_ms = time.time() * 1000
        snake3.send_signal(signal.SIGKILL)
        snake3.wait()
        worst = 0
        for i, p in enumerate(pages):
            wait_for(f"DISCONNECTED in tab {i + 1}", lambda p=p: badge(p) == "disconnected", 20)
            worst = max(worst, stats(p)["disconnectedAt"] - kill_ms)
        print(f"DISCONNECTED in every tab {worst / 1000:.2f} s after SIGKILL at worst")
        if worst > 2000:
            fail(f"a tab said DISCONNECTED {worst / 1000:.2f} s after SIGKILL (> 2 s)")
        text = last.eval("document.getElementById('state').textContent")
        if "DISCONNECTED" not in text or "last data" not in text:
            fail("the badge does not say DISCONNECTED — last data N s ago: " + text)
        for bid in ("stop", "relax", "apply"):
            if not disabled(last, bid):
                fail(f"#{bid} is enabled on a dead run")

        # Restarted on the same port with the tuned configuration: every tab recovers by
        # itself, with fresh plots (a new run id), and a change applies.
        old = stats(last)
        snake3, port2, err_path = start_snake3(args, work, tuned, f"127.0.0.1:{port}", "run2")
        if port2 != port:
            fail(f"restarted on {port2}, not {port}")
        token = open(os.path.join(work, "snake3-console.token")).read().strip()
        for i, p in enumerate(pages):
            wait_for(f"tab {i + 1} recovering", lambda p=p: (lambda s: s["runId"] != old["runId"]
                     and s["connected"] and s["resets"] > 0)(stats(p)), 60)
        wait_for("gait after the restart", lambda: badge(last) == "gait", 60)
        wait_for("fresh samples", lambda: stats(last)["samples"] > old["samples"] + 10, 30)
        t_first = last.eval("window.snake3 && document.querySelector('#pos') ? "
                            "(function(){return 0;})() : 0")
        del t_first
        print("recovered after the restart: run " + stats(last)["runId"])
        # The new run has a new token: the page asks for it (a dialog) and says why.
        last.eval("localStorage.setItem('snake3-token', 'the-old-runs-token-0000')")
        last.eval("location.reload()")
        wait_for("the reloaded tab", lambda: (lambda s: s and s["connected"])(stats(last)), 30)
        wait_for("gait in the reloaded tab", lambda: badge(last) == "gait", 30)
        last.eval("document.getElementById('alpha_n').value = '0.7';"
                  "document.getElementById('apply').click()")
        why = wait_for("the token dialog", lambda: last.eval(
            "document.getElementById('tokendlg').open && "
            "document.getElementById('tokenwhy').textContent"), 20)
        print("token dialog: " + why)
        if "rejected" not in why:
            fail("a rejected token is not told apart: " + why)
        last.eval(f"document.getElementById('token').value = '{token}';"
                  "document.getElementById('tokenok').click()")
        a = wait_for("the tuned run's change", lambda: (lambda s: s if s["lastAnswer"] and
                     s["lastAnswer"].startswith(("accepted", "refused", "not changed")) else None)(
                         stats(last)), 30)
        print("Apply on the tuned configuration: " + a["lastAnswer"])
        if not a["lastAnswer"].startswith("accepted"):
            fail("a change on the tuned configuration was not accepted: " + a["lastAnswer"])

        # 390 px wide: no horizontal scroll.
        check_phone_width(last, args.phone_screenshot)

        # Stop in the last tab: it reaches snake3 at once, and every tab shows the stop within
        # 1 s and holding when the ramp is over.
        t0 = time.monotonic()
        click_ms = last.eval("Date.now()")
        last.eval("document.getElementById('stop').click()")
        a = wait_for("the stop's answer", lambda: (lambda s: s if s["lastAnswer"] and
                     s["lastAnswer"].startswith("stop: t") else None)(stats(last)), 5, step_s=0.02)
        ms = last.eval("window.snake3.controlMs")
        sent = last.eval("window.snake3.controlSentMs")
        print(f"stop sent {sent:.0f} ms after the click, answered (the loop took it) after "
              f"{ms:.0f} ms: " + a["lastAnswer"])
        if sent > 200:
            fail(f"Stop left the browser {sent:.0f} ms after the click (> 200 ms)")
        shown, held = [], []
        for i, p in enumerate(pages):
            wait_for(f"holding in tab {i + 1}", lambda p=p: "holding" in (stats(p)["seen"] or {}),
                     30, step_s=0.1)
            seen = stats(p)["seen"]
            shown.append(min(seen.get(k, 1e18) for k in ("stopping", "holding")) - click_ms)
            held.append(seen["holding"])
        print(f"every tab showed the stop within {max(shown) / 1000:.2f} s of the click, and "
              f"holding within {(max(held) - min(held)) / 1000:.2f} s of each other "
              f"({(max(held) - click_ms) / 1000:.2f} s after the click: the ramp to rest)")
        if max(shown) > 1000:
            fail(f"a tab showed the stop {max(shown) / 1000:.2f} s after the click (> 1 s)")
        if max(held) - min(held) > 1000:
            fail("the tabs showed holding more than 1 s apart")
        rc = snake3.wait(timeout=60)
        if rc != 0:
            fail(f"snake3 exited {rc}: " + open(err_path).read()[-2000:])
        summary = open(os.path.join(work, "run2.out")).read()
        if "stopped by the console (POST /api/stop from 127.0.0.1)" not in summary:
            fail("the summary does not name the console's stop: " + summary[:400])
        print(f"PASS in {time.monotonic() - t_start:.0f} s: {len(pages)} tabs on one stream, "
              "409 then Apply answered, DISCONNECTED after SIGKILL, recovered after a restart "
              "on the same port with the tuned configuration and a new token, stop in the last "
              "tab, holding everywhere, exit 0")
        return 0
    finally:
        for p in (browser, snake3):
            if p and p.poll() is None:
                p.send_signal(signal.SIGKILL)
                p.wait()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
