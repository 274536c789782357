"""What the console's browser tests share: a DevTools client on the standard library (a minimal
RFC 6455 websocket), headless Chromium started with a DevTools port, snake3 started with its
console, and the page's checks both tests make.
"""
import base64
import json
import os
import re
import shutil
import socket
import struct
import subprocess
import sys
import time
import urllib.request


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
        self.sock = socket.create_connection((host, port), timeout=180)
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


def start_snake3(args, work, config, http, name, extra=()):
    err_path = os.path.join(work, name + ".err")
    cmd = [args.snake3, "run", "--config", config, "--sim", "--realtime", "--no-rt",
           "--duration", "600", "--http", http]
    for s in list(args.set) + list(extra):
        cmd += ["--set", s]
    with open(err_path, "w") as err, open(os.path.join(work, name + ".out"), "w") as out:
        proc = subprocess.Popen(cmd, cwd=work, stdout=out, stderr=err)

    def console_port():
        if proc.poll() is not None:
            fail(f"snake3 exited {proc.returncode}: " + open(err_path).read()[-2000:])
        m = re.search(r"console: http://127\.0\.0\.1:(\d+)/", open(err_path).read())
        return int(m.group(1)) if m else None

    port = wait_for("the console's URL in the log", console_port, 60)
    return proc, port, err_path


def start_browser(chromium, work, window, background=False):
    """Headless Chromium on about:blank with a DevTools port; returns (process, port).
    background: tabs in the background are not throttled (requestAnimationFrame paused), so each
    keeps drawing as a tab in front would."""
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--no-default-browser-check", "--disable-extensions", "--remote-debugging-port=0"]
    if background:
        flags += ["--disable-background-timer-throttling", "--disable-renderer-backgrounding",
                  "--disable-backgrounding-occluded-windows"]
    flags += ["--user-data-dir=" + os.path.join(work, "profile"), "--window-size=" + window,
              "about:blank"]
    browser = subprocess.Popen([chromium] + flags, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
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
    return browser, devtools_port


def page_targets(devtools_port):
    """The DevTools websocket URLs of the browser's page targets."""
    with urllib.request.urlopen(f"http://127.0.0.1:{devtools_port}/json/list") as r:
        return [t["webSocketDebuggerUrl"] for t in json.load(r) if t.get("type") == "page"]


def check_phone_width(page, screenshot=None):
    """390 px wide the page does not scroll sideways; `screenshot`: a PNG of the whole page."""
    page.call("Emulation.setDeviceMetricsOverride", width=390, height=844, deviceScaleFactor=1,
              mobile=True)
    time.sleep(1)
    sw = page.eval("document.documentElement.scrollWidth")
    if sw > 390:
        fail(f"the page scrolls sideways at 390 px ({sw} px wide)")
    if screenshot:
        time.sleep(2)
        shot = page.call("Page.captureScreenshot", format="png", captureBeyondViewport=True)
        with open(screenshot, "wb") as f:
            f.write(base64.b64decode(shot["data"]))
        print("screenshot: " + screenshot)
    page.call("Emulation.clearDeviceMetricsOverride")
