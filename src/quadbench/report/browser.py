"""Drive a headless Chromium through the DevTools protocol over a pipe (no extra packages).

Used to check the report the way a reader sees it (console errors, network requests,
rendered figures, table widths) and to take the README's screenshots. Chromium is started
with ``--remote-debugging-pipe``: it reads protocol messages on file descriptor 3 and
writes on 4, each a JSON object ended by a NUL byte. Nothing listens on a network port.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

from ..errors import QuadbenchError

__all__ = ["HEADLESS_FLAGS", "Browser", "find_chromium"]

HEADLESS_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-extensions", "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
)
"""Flags that make Chromium start headless, offline and quiet on a server."""


def find_chromium() -> str | None:
    """Return the path of a Chromium or Chrome executable, or None."""
    env = os.environ.get("QUADBENCH_CHROMIUM")
    if env:
        return env
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


class Browser:
    """A headless Chromium with one page, driven over the DevTools pipe.

    Use as a context manager. Events (console messages, exceptions, requests) are kept
    in :attr:`events` as ``(method, params)`` pairs.

    Parameters
    ----------
    executable : str or None
        Chromium to start (default: :func:`find_chromium`).
    width, height : int
        Viewport size [CSS px].
    timeout : float
        Seconds to wait for one protocol answer.
    """

    def __init__(self, executable: str | None = None, width: int = 1280, height: int = 900,
                 timeout: float = 60.0) -> None:
        exe = executable or find_chromium()
        if exe is None:
            raise QuadbenchError("no Chromium found (install Debian's 'chromium' or set "
                                 "QUADBENCH_CHROMIUM)")
        self.exe = exe
        self.width, self.height = width, height
        self.timeout = timeout
        self.events: list[tuple[str, dict[str, Any]]] = []
        self._id = 0
        self._buf = b""
        self._proc: subprocess.Popen[bytes] | None = None
        self._profile: str | None = None
        self.session: str | None = None

    # -- process -------------------------------------------------------------------------
    def __enter__(self) -> Browser:
        self._profile = tempfile.mkdtemp(prefix="quadbench-chromium-")
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()

        def fds() -> None:  # in the child: the protocol's fixed descriptors 3 and 4
            os.dup2(to_child_r, 3)
            os.dup2(from_child_w, 4)

        args = [self.exe, *HEADLESS_FLAGS, "--remote-debugging-pipe",
                f"--user-data-dir={self._profile}",
                f"--window-size={self.width},{self.height}", "about:blank"]
        self._proc = subprocess.Popen(args, stdin=subprocess.DEVNULL,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      pass_fds=(3, 4), preexec_fn=fds)  # noqa: PLW1509
        os.close(to_child_r)
        os.close(from_child_w)
        target = self.call("Target.createTarget", {"url": "about:blank"}, session=False)
        att = self.call("Target.attachToTarget", {"targetId": target["targetId"],
                                                  "flatten": True}, session=False)
        self.session = att["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable")
        self.call("Emulation.setDeviceMetricsOverride", {
            "width": self.width, "height": self.height, "deviceScaleFactor": 1,
            "mobile": False})
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop Chromium and remove its temporary profile."""
        if self._proc is not None:
            try:
                self.call("Browser.close", session=False, wait=False)
            except (OSError, QuadbenchError):
                pass
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
            for fd in (self._to_child, self._from_child):
                try:
                    os.close(fd)
                except OSError:
                    pass
            self._proc = None
        if self._profile is not None:
            shutil.rmtree(self._profile, ignore_errors=True)
            self._profile = None

    # -- protocol ------------------------------------------------------------------------
    def _read(self, deadline: float) -> dict[str, Any]:
        import select

        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise QuadbenchError("Chromium did not answer in time")
            ready, _, _ = select.select([self._from_child], [], [], left)
            if not ready:
                continue
            chunk = os.read(self._from_child, 1 << 20)
            if not chunk:
                raise QuadbenchError("Chromium closed the DevTools pipe")
            self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        out: dict[str, Any] = json.loads(msg)
        return out

    def call(self, method: str, params: dict[str, Any] | None = None, *, session: bool = True,
             wait: bool = True) -> dict[str, Any]:
        """Send one protocol command and return its result (events are stored)."""
        self._id += 1
        msg: dict[str, Any] = {"id": self._id, "method": method, "params": params or {}}
        if session and self.session is not None:
            msg["sessionId"] = self.session
        os.write(self._to_child, json.dumps(msg).encode() + b"\0")
        if not wait:
            return {}
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise QuadbenchError(f"{method}: {reply['error'].get('message')}")
                result: dict[str, Any] = reply.get("result", {})
                return result
            if "method" in reply:
                self.events.append((reply["method"], reply.get("params", {})))

    def pump(self, seconds: float) -> None:
        """Collect events for ``seconds``."""
        deadline = time.monotonic() + seconds
        try:
            while time.monotonic() < deadline:
                reply = self._read(deadline)
                if "method" in reply:
                    self.events.append((reply["method"], reply.get("params", {})))
        except QuadbenchError:
            pass

    # -- page ----------------------------------------------------------------------------
    def open(self, path: str | Path, wait_for: str | None = None, timeout: float = 120.0) -> None:
        """Load a local file; with ``wait_for`` (a JavaScript expression) wait until it is true."""
        url = Path(path).resolve().as_uri()
        self.call("Page.navigate", {"url": url})
        deadline = time.monotonic() + timeout
        cond = wait_for or "document.readyState === 'complete'"
        # false while the page is still loading (its body may not exist yet)
        probe = (f"(function () {{ try {{ return Boolean({cond}); }} "
                 "catch (e) { return false; } })()")
        while not self.eval(probe):
            if time.monotonic() > deadline:
                raise QuadbenchError(f"the page did not reach {cond!r} in {timeout:g} s")
            self.pump(0.2)

    def eval(self, expression: str) -> Any:
        """Evaluate JavaScript in the page (promises awaited) and return its JSON value."""
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                           "awaitPromise": True})
        if "exceptionDetails" in r:
            d = r["exceptionDetails"]
            text = d.get("exception", {}).get("description") or d.get("text")
            raise QuadbenchError(f"JavaScript error: {text}")
        return r.get("result", {}).get("value")

    def screenshot(self, clip: dict[str, float] | None = None, fmt: str = "png",
                   quality: int | None = None, scale: float = 1.0) -> bytes:
        """Return a screenshot of the page (``clip`` in page CSS px: x, y, width, height).

        ``scale`` is image pixels per CSS px of the clip (below 1: a smaller picture).
        """
        import base64

        params: dict[str, Any] = {"format": fmt, "captureBeyondViewport": True}
        if quality is not None:
            params["quality"] = quality
        if clip is not None:
            params["clip"] = {**clip, "scale": scale}
        return base64.b64decode(self.call("Page.captureScreenshot", params)["data"])

    # -- what happened -------------------------------------------------------------------
    def console_errors(self) -> list[str]:
        """Console errors, uncaught exceptions and error log entries seen so far."""
        out = []
        for method, p in self.events:
            if method == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                out.append(d.get("exception", {}).get("description") or d.get("text", "?"))
            elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append(" ".join(str(a.get("value", a.get("description", "")))
                                    for a in p.get("args", [])))
            elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                out.append(p["entry"].get("text", "?"))
        return out

    def requests(self) -> list[str]:
        """URLs of every request the page made (inline ``data:`` and ``blob:`` URLs excluded)."""
        urls = [p.get("request", {}).get("url", "") for m, p in self.events
                if m == "Network.requestWillBeSent"]
        return [u for u in urls if not u.startswith(("data:", "blob:"))]
