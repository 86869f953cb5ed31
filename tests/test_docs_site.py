"""The docs site builds with `mkdocs build --strict`, and in headless Chromium every picture and plot of its
home page and of a results page loads (naturalWidth > 0).

The browser is Debian's `chromium`, driven over the DevTools protocol on a pipe (`--remote-debugging-pipe`:
JSON messages separated by NUL on file descriptors 3 and 4), so no browser driver or client library is
needed; the site is served over HTTP from the build folder, as a web host would serve it. A missing
mkdocs or chromium fails these tests: CI installs both (.ci/run)."""

from __future__ import annotations

import functools
import http.server
import json
import os
import select
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run"]

#: every <img> of the page once each has loaded or failed: its URL and natural width (0: not loaded)
IMAGES_JS = """(async () => {
  const imgs = [...document.images];
  await Promise.all(imgs.map(i => i.complete ? null : new Promise(r => { i.onload = i.onerror = r; })));
  return imgs.map(i => ({src: i.currentSrc || i.src, width: i.naturalWidth}));
})()"""


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    try:
        import mkdocs  # noqa: F401
        import material  # noqa: F401
    except ImportError as e:
        pytest.fail(f"the docs tests need the docs extra (pip install -e '.[docs]'): {e}")
    out = tmp_path_factory.mktemp("site")
    build = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
                           cwd=ROOT, capture_output=True, text=True, timeout=600,
                           env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert build.returncode == 0, build.stderr[-4000:]
    return out


class _Handler(http.server.SimpleHTTPRequestHandler):
    blocked: set[str] = set()          # paths answered 404, to show that a missing picture is caught

    def do_GET(self):
        if self.path.split("?")[0] in self.blocked:
            self.send_error(404)
        else:
            super().do_GET()

    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server(site):
    handler = functools.partial(_Handler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


class Chromium:
    """Headless Chromium over the DevTools protocol on a pipe."""

    def __init__(self, exe: str, profile: Path):
        # the shell maps our stdin pipe to the browser's fd 3 (commands in) and our stdout pipe to its
        # fd 4 (replies out)
        self.proc = subprocess.Popen(
            ["sh", "-c", 'exec "$0" "$@" 3<&0 4>&1 0</dev/null 1>/dev/null', exe, *CHROMIUM_FLAGS,
             f"--user-data-dir={profile}", "--remote-debugging-pipe", "about:blank"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self.buffer, self.next_id, self.events = b"", 0, []

    def send(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict:
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        self.proc.stdin.write(json.dumps(message).encode() + b"\0")
        self.proc.stdin.flush()
        while True:
            reply = self._read(timeout)
            if reply.get("id") == self.next_id:
                assert "error" not in reply, (method, reply["error"])
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method: str, session: str, timeout: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout
        while True:
            for i, e in enumerate(self.events):
                if e.get("method") == method and e.get("sessionId") == session:
                    return self.events.pop(i)
            self.events.append(self._read(deadline - time.monotonic()))

    def _read(self, timeout: float) -> dict:
        deadline = time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        while b"\0" not in self.buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise TimeoutError("no reply from chromium")
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                raise RuntimeError(f"chromium closed the pipe (exit {self.proc.poll()})")
            self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def images(self, url: str) -> list[dict]:
        """Every <img> of the page at url once it has loaded: [{src, width}]. Each page opens in a browser
        context of its own, so nothing comes from an earlier page's cache."""
        context = self.send("Target.createBrowserContext")["browserContextId"]
        target = self.send("Target.createTarget", {"url": "about:blank", "browserContextId": context})["targetId"]
        session = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        self.send("Page.enable", session=session)
        self.events.clear()
        self.send("Page.navigate", {"url": url}, session=session)
        self.wait_event("Page.loadEventFired", session)
        result = self.send("Runtime.evaluate", {"expression": IMAGES_JS, "awaitPromise": True,
                                                 "returnByValue": True}, session=session)
        self.send("Target.closeTarget", {"targetId": target})
        self.send("Target.disposeBrowserContext", {"browserContextId": context})
        return result["result"]["value"]

    def close(self):
        try:
            self.send("Browser.close", timeout=10)
        except (TimeoutError, RuntimeError, BrokenPipeError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    exe = shutil.which("chromium")
    if exe is None:
        pytest.fail("the docs tests need Debian's chromium (apt-get install chromium)")
    b = Chromium(exe, tmp_path_factory.mktemp("chromium-profile"))
    yield b
    b.close()


def _results_page(site: Path) -> str:
    """A results page with a sweep's Pareto plot, a table's ms-per-pass plot and a stored picture."""
    page = site / "results" / "2026-12-14-h100" / "index.html"
    assert page.is_file()
    return "/results/2026-12-14-h100/"


def test_home_page_pictures_load(server, browser):
    images = browser.images(server + "/")
    assert len(images) >= 7, images                  # the samples row of the home page
    assert [i["src"] for i in images if i["width"] == 0] == []


def test_results_page_plots_load(server, browser, site):
    images = browser.images(server + _results_page(site))
    names = [i["src"].rsplit("/", 1)[-1] for i in images]
    assert {"sweep-pareto.png", "table-passes.png", "sweep.png"} <= set(names), names
    assert [i["src"] for i in images if i["width"] == 0] == []


def test_a_missing_picture_is_caught(server, browser):
    """The check above can fail: the same home page with one picture answered 404."""
    _Handler.blocked = {"/captures/samples/cave.png"}
    try:
        images = browser.images(server + "/")
    finally:
        _Handler.blocked = set()
    assert [i["src"].rsplit("/", 1)[-1] for i in images if i["width"] == 0] == ["cave.png"]
