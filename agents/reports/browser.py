"""Headless Chromium, driven over the DevTools protocol on a pipe: screenshots of a report.

No Selenium, no websocket library: ``--remote-debugging-pipe`` gives the protocol on file
descriptors 3 (commands in) and 4 (replies out), NUL-separated JSON. That is enough to open
a page, press keys, read the DOM and capture PNGs, which is what the report's browser test
and ``robodraw report --screenshot`` need.
"""

from __future__ import annotations

import base64
import contextlib
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

from robodraw_core.errors import RobodrawError

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome",
            "headless_shell")


class BrowserError(RobodrawError):
    """No usable browser, or the browser failed to render the page."""


def find_browser() -> str | None:
    """``$ROBODRAW_BROWSER``, else the first Chromium-like executable on ``PATH``."""
    env = os.environ.get("ROBODRAW_BROWSER")
    if env:
        return env if shutil.which(env) else None
    return next((p for p in map(shutil.which, BROWSERS) if p), None)


class Browser:
    """One headless browser and one page (tab), closed on exit."""

    def __init__(self, width: int = 1280, height: int = 1000, timeout_s: float = 30.0) -> None:
        exe = find_browser()
        if exe is None:
            raise BrowserError("no Chromium found: install it (Debian: apt-get install chromium) or "
                               "set ROBODRAW_BROWSER to its executable")
        self.timeout_s = timeout_s
        self._profile = tempfile.mkdtemp(prefix="robodraw-browser-")
        r_in, w_in = os.pipe()  # we write commands -> browser reads fd 3
        r_out, w_out = os.pipe()  # browser writes replies on fd 4 -> we read
        # move the child's ends out of the way of 3 and 4 before dup2 puts them there
        hi_r = fcntl.fcntl(r_in, fcntl.F_DUPFD, 10)
        hi_w = fcntl.fcntl(w_out, fcntl.F_DUPFD, 10)
        os.close(r_in)
        os.close(w_out)

        def child_fds() -> None:
            os.dup2(hi_r, 3)
            os.dup2(hi_w, 4)

        args = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--no-first-run", "--no-default-browser-check", "--hide-scrollbars", "--mute-audio",
                "--remote-debugging-pipe", f"--user-data-dir={self._profile}",
                f"--window-size={width},{height}", "about:blank"]
        self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, pass_fds=(3, 4, hi_r, hi_w),
                                     preexec_fn=child_fds)
        os.close(hi_r)
        os.close(hi_w)
        self._w, self._r = w_in, r_out
        self._buf = b""
        self._id = 0
        self._events: list[dict[str, Any]] = []
        self.session = ""
        try:
            target = self.call("Target.createTarget", {"url": "about:blank"}, session=None)["targetId"]
            self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True},
                                     session=None)["sessionId"]
            self.call("Page.enable")
            self.call("Runtime.enable")
            self.call("Emulation.setDeviceMetricsOverride",
                      {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})
        except BaseException:
            self.close()
            raise

    # --- protocol --------------------------------------------------------------------------
    def _read_message(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError(f"the browser did not answer within {self.timeout_s:.0f} s")
            ready, _, _ = select.select([self._r], [], [], left)
            if ready:
                chunk = os.read(self._r, 1 << 20)
                if not chunk:
                    raise BrowserError("the browser exited")
                self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method: str, params: dict[str, Any] | None = None, session: str | None = "") -> Any:
        self._id += 1
        msg: dict[str, Any] = {"id": self._id, "method": method, "params": params or {}}
        sid = self.session if session == "" else session
        if sid:
            msg["sessionId"] = sid
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + self.timeout_s
        while True:
            m = self._read_message(deadline)
            if m.get("id") == self._id:
                if "error" in m:
                    raise BrowserError(f"{method}: {m['error'].get('message', m['error'])}")
                return m.get("result", {})
            if "method" in m:
                self._events.append(m)

    def wait_event(self, name: str) -> dict[str, Any]:
        deadline = time.monotonic() + self.timeout_s
        while True:
            for k, e in enumerate(self._events):
                if e["method"] == name:
                    return self._events.pop(k)
            m = self._read_message(deadline)
            if "method" in m:
                self._events.append(m)

    # --- what the tests and the CLI use --------------------------------------------------------
    def open(self, url: str) -> None:
        self._events.clear()
        self.call("Page.navigate", {"url": url})
        self.wait_event("Page.loadEventFired")

    def eval(self, expression: str) -> Any:
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                           "awaitPromise": True})
        if "exceptionDetails" in r:
            raise BrowserError(f"page script failed: {r['exceptionDetails'].get('text', '')}")
        return r["result"].get("value")

    def key(self, key: str, code: int) -> None:
        """A real key press (down + up) sent to the focused page, as a person would."""
        for kind in ("rawKeyDown", "keyUp"):
            self.call("Input.dispatchKeyEvent", {"type": kind, "key": key, "code": key,
                                                 "windowsVirtualKeyCode": code, "nativeVirtualKeyCode": code})

    def screenshot(self, path: str | Path, full_page: bool = False) -> Path:
        params: dict[str, Any] = {"format": "png"}
        if full_page:
            m = self.call("Page.getLayoutMetrics")["cssContentSize"]
            params.update(captureBeyondViewport=True,
                          clip={"x": 0, "y": 0, "width": m["width"], "height": m["height"], "scale": 1})
        data = base64.b64decode(self.call("Page.captureScreenshot", params)["data"])
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
        return p

    def close(self) -> None:
        try:
            if self.proc.poll() is None:
                with contextlib.suppress(BrowserError, OSError):
                    self.call("Browser.close", session=None)
                try:
                    self.proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait()
        finally:
            for fd in (self._w, self._r) if hasattr(self, "_w") else ():
                with contextlib.suppress(OSError):
                    os.close(fd)
            shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def shrink_png(path: Path, max_bytes: int = 200_000) -> Path:
    """Re-encode with a palette (fewer colours until it fits): README pictures stay small."""
    from PIL import Image

    if path.stat().st_size <= max_bytes:
        return path
    img = Image.open(path).convert("RGB")
    for colours in (128, 64, 32, 16):
        img.quantize(colors=colours, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
        if path.stat().st_size <= max_bytes:
            break
    return path


def screenshot(html: str | Path, png: str | Path, fragment: str = "", width: int = 1280,
               height: int = 1400, max_bytes: int | None = None) -> Path:
    """Render ``html`` (a file) at ``width`` x ``height`` into ``png``; ``fragment`` e.g. ``exec=3``."""
    url = Path(html).resolve().as_uri() + (f"#{fragment}" if fragment else "")
    with Browser(width, height) as b:
        b.open(url)
        b.eval("document.fonts ? document.fonts.ready.then(() => true) : true")
        out = b.screenshot(png)
    return shrink_png(out, max_bytes) if max_bytes else out
