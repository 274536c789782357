#!/usr/bin/env python3
"""The operator console's page in headless Chromium against a running sim.

Starts `snake3 run --sim --realtime --http 127.0.0.1:0`, loads the page in headless Chromium
(Debian's `chromium`) driven over the DevTools protocol (a minimal websocket client on the
standard library), in three tabs at once (`--pages`, three browsers' worth of streams), sees the
plots update in every one (telemetry samples received and drawn, uPlot canvases present),
presses Stop in the first, and sees the state become `holding` in all; snake3 then exits 0.

Exit 0 passed, 1 failed, 77 skipped (no Chromium). `--screenshot FILE` also saves a PNG of the
page while the gait runs (how docs/console.png is made). Timeouts are generous; nothing here
asserts a duration.
"""
import argparse
import base64
import json
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request

SKIP = 77


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


class WebSocket:
    """Just enough of RFC 6455 for the DevTools protocol: text frames, client masking."""

    def __init__(self, url):
        m = re.match(r"ws://([^:/]+):(\d+)(/.*)", url)
        if not m:
            raise ValueError(url)
        host, port, path = m.group(1), int(m.group(2)), m.group(3)
        self.sock = socket.create_connection((host, port), timeout=30)
        key = base64.b64encode(os.urandom(16)).decode()
        req = (f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
               f"Sec-WebSocket-Version: 13\r\n\r\n")
        self.sock.sendall(req.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("websocket handshake: connection closed")
            head += chunk
        status, _, rest = head.partition(b"\r\n\r\n")
        if b" 101 " not in status.split(b"\r\n")[0]:
            raise ConnectionError("websocket handshake: " + status.decode(errors="replace"))
        self.buf = rest

    def send(self, text):
        data = text.encode()
        mask = os.urandom(4)
        n = len(data)
        if n < 126:
            header = struct.pack("!BB", 0x81, 0x80 | n)
        elif n < 65536:
            header = struct.pack("!BBH", 0x81, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x81, 0x80 | 127, n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
        self.sock.sendall(header + mask + masked)

    def _read(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("websocket closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self):
        message = b""
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._read(8))[0]
            payload = self._read(n)
            opcode = b0 & 0x0F
            if opcode == 0x8:
                raise ConnectionError("websocket closed by the browser")
            if opcode in (0x9, 0xA):  # ping/pong: ignore
                continue
            message += payload
            if b0 & 0x80:
                return message.decode()


class DevTools:
    def __init__(self, ws_url):
        self.ws = WebSocket(ws_url)
        self.next_id = 0

    def call(self, method, **params):
        self.next_id += 1
        mid = self.next_id
        self.ws.send(json.dumps({"id": mid, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == mid:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})

    def eval(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")


def wait_for(what, pred, timeout_s, step_s=0.1):
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        last = pred()
        if last:
            return last
        time.sleep(step_s)
    fail(f"timed out waiting for {what} (last: {last!r})")


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--snake3", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--screenshot", help="save a PNG of the running page here")
    ap.add_argument("--set", action="append", default=[], help="passed to snake3 run --set")
    ap.add_argument("--window", default="1280,1000", help="the browser's window size W,H")
    ap.add_argument("--pages", type=int, default=3, help="tabs with the page open at once")
    args = ap.parse_args()

    chromium = find_chromium()
    if not chromium:
        print("SKIP: no chromium (apt-get install chromium)")
        return SKIP

    work = tempfile.mkdtemp(prefix="snake3-browser-")
    snake3 = None
    browser = None
    try:
        err_path = os.path.join(work, "snake3.err")
        cmd = [args.snake3, "run", "--config", args.config, "--sim", "--realtime", "--no-rt",
               "--duration", "60", "--http", "127.0.0.1:0"]
        for s in args.set:
            cmd += ["--set", s]
        with open(err_path, "w") as err, open(os.path.join(work, "snake3.out"), "w") as out:
            snake3 = subprocess.Popen(cmd, cwd=work, stdout=out, stderr=err)

        def console_port():
            m = re.search(r"console: http://127\.0\.0\.1:(\d+)/", open(err_path).read())
            return int(m.group(1)) if m else None

        port = wait_for("the console's URL in the log", console_port, 30)
        token = open(os.path.join(work, "snake3-console.token")).read().strip()

        browser = subprocess.Popen(
            [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--no-default-browser-check", "--disable-extensions", "--remote-debugging-port=0",
             # Each tab stands for a browser of its own: none is throttled as a background tab
             # (requestAnimationFrame paused), as it would not be on three laptops.
             "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
             "--disable-backgrounding-occluded-windows",
             "--user-data-dir=" + os.path.join(work, "profile"), "--window-size=" + args.window,
             "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        devtools_port = None
        deadline = time.monotonic() + 60
        while devtools_port is None and time.monotonic() < deadline:
            line = browser.stderr.readline()
            if not line:
                break
            m = re.search(r"DevTools listening on ws://127\.0\.0\.1:(\d+)/", line)
            if m:
                devtools_port = int(m.group(1))
        if devtools_port is None:
            fail("chromium gave no DevTools port")

        def page_targets():
            with urllib.request.urlopen(f"http://127.0.0.1:{devtools_port}/json/list") as r:
                return [t["webSocketDebuggerUrl"] for t in json.load(r) if t.get("type") == "page"]

        url = f"http://127.0.0.1:{port}/#token={token}"
        first_page = wait_for("a page target", page_targets, 30)[0]
        with urllib.request.urlopen(f"http://127.0.0.1:{devtools_port}/json/version") as r:
            browser_ws = json.load(r)["webSocketDebuggerUrl"]
        root = DevTools(browser_ws)
        for _ in range(args.pages - 1):
            root.call("Target.createTarget", url=url, newWindow=True)
        dt = DevTools(first_page)
        dt.call("Page.enable")
        dt.call("Page.navigate", url=url)
        pages = [dt]
        for ws in wait_for(f"{args.pages} page targets",
                           lambda: (lambda t: t if len(t) >= args.pages else None)(page_targets()),
                           30):
            if ws != first_page:
                pages.append(DevTools(ws))

        # The plots update in every tab: samples arrive over the stream and are drawn.
        def stats(p):
            v = p.eval("window.snake3 ? JSON.stringify(window.snake3) : null")
            return json.loads(v) if v else None

        firsts = [wait_for("the page's first samples", lambda p=p: stats(p), 30) for p in pages]
        for i, p in enumerate(pages):
            wait_for(f"telemetry samples drawn in tab {i + 1}",
                     lambda p=p, f=firsts[i]: (lambda s: s["samples"] > f["samples"] + 25 and
                                               s["draws"] > 10)(stats(p)), 30)
            canvases = p.eval("document.querySelectorAll('#pos canvas, #load canvas').length")
            if not canvases or canvases < 2:
                fail(f"the plots of tab {i + 1} have no canvas ({canvases})")
        wait_for("state gait on the page",
                 lambda: dt.eval("document.getElementById('state').dataset.state") == "gait", 30)
        if args.screenshot:
            time.sleep(3)  # a few seconds of plot history in the picture
            shot = dt.call("Page.captureScreenshot", format="png")
            with open(args.screenshot, "wb") as f:
                f.write(base64.b64decode(shot["data"]))
            print("screenshot: " + args.screenshot)

        # Stop: the page's button, then the state becomes holding (the ramp, the hold policy).
        dt.eval("document.getElementById('stop').click()")
        state = wait_for(
            "state holding on the page",
            lambda: (lambda s: s if s == "holding" else None)(
                dt.eval("document.getElementById('state').dataset.state")), 40)
        print("page state: " + state)
        for i, p in enumerate(pages[1:], start=2):
            wait_for(f"state holding in tab {i}",
                     lambda p=p: p.eval("document.getElementById('state').dataset.state") ==
                     "holding", 20)
        rc = snake3.wait(timeout=60)
        if rc != 0:
            fail(f"snake3 exited {rc}: " + open(err_path).read()[-2000:])
        print(f"PASS: plots updated in {len(pages)} tabs, stop pressed, state holding, exit 0")
        return 0
    finally:
        for p in (browser, snake3):
            if p and p.poll() is None:
                p.send_signal(signal.SIGKILL)
                p.wait()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
