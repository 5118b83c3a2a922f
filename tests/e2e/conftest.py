"""End-to-end fixtures: a real ``streamlit run app.py`` on a free port and Debian's Chromium driven by Playwright.

The server fixture waits on ``/_stcore/health``; the browser fixture skips (with the reason) when ``/usr/bin/chromium``
or the Playwright package is missing, except under CI (``CI=true``, set by CI services; ``.ci/run`` installs Chromium),
where a missing browser is a failure: a CI run must never pass with its browser tests silently skipped (see
``browser_env.py``). Screenshots go to ``tests/artifacts/`` (git-ignored).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.e2e.browser_env import CHROMIUM, missing_browser_reason, require_playwright, skip_or_fail

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "app.py"
ARTIFACTS = ROOT / "tests" / "artifacts"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
SERVER_START_TIMEOUT_S = 90.0
EXPECT_TIMEOUT_MS = 30_000  # a shared 2-core machine: the first script run (imports, fits) can take several seconds


def free_port() -> int:
    """A TCP port nobody listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_healthy(url: str, proc: subprocess.Popen, timeout_s: float, log: Path) -> None:
    """Poll ``/_stcore/health`` until it answers ``ok``; fail with the server log if it dies or times out."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"streamlit exited with {proc.returncode}:\n{log.read_text(errors='replace')}")
        try:
            with urllib.request.urlopen(f"{url}/_stcore/health", timeout=2) as resp:
                if resp.status == 200:
                    return
        except (urllib.error.URLError, ConnectionError, TimeoutError):
            pass
        time.sleep(0.2)
    raise RuntimeError(f"streamlit did not become healthy in {timeout_s:.0f} s:\n{log.read_text(errors='replace')}")


def start_server(port: int, log: Path, env: dict[str, str] | None = None) -> subprocess.Popen:
    """Start ``streamlit run app.py`` headless on ``port`` (the caller stops it)."""
    cmd = [sys.executable, "-m", "streamlit", "run", str(APP), "--server.port", str(port),
           "--server.headless", "true", "--server.address", "127.0.0.1", "--browser.gatherUsageStats", "false",
           "--server.fileWatcherType", "none"]
    full_env = {**os.environ, **(env or {})}
    full_env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), full_env.get("PYTHONPATH", "")) if p)
    fh = log.open("w")
    return subprocess.Popen(cmd, cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT, env=full_env)


def stop_server(proc: subprocess.Popen, sig: int = signal.SIGTERM) -> None:
    """Stop a server process (only that process) with ``sig``, default SIGTERM (:func:`start_server`'s; nginx's
    master stops its own workers on SIGQUIT); killed when it has not exited 10 s later."""
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="session")
def app_url(artifacts: Path) -> Iterator[str]:
    """Base URL of a running crashdash app (one server for the session)."""
    port = free_port()
    log = artifacts / "streamlit-server.log"
    proc = start_server(port, log)
    url = f"http://127.0.0.1:{port}"
    try:
        wait_healthy(url, proc, SERVER_START_TIMEOUT_S, log)
        yield url
    finally:
        stop_server(proc)


@pytest.fixture(scope="session", autouse=True)
def browser_available() -> None:
    """Before any e2e fixture (no server is started for nothing): skip when no browser, fail under CI."""
    reason = missing_browser_reason()
    if reason is not None:
        skip_or_fail(reason)


@pytest.fixture(scope="session")
def browser():
    """Headless Debian Chromium under Playwright (sync API); skipped when either is missing (a failure under CI)."""
    sync_api = require_playwright()
    sync_api.expect.set_options(timeout=EXPECT_TIMEOUT_MS)
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture()
def page(browser):
    context = browser.new_context(viewport={"width": 1500, "height": 1000}, device_scale_factor=1)
    pg = context.new_page()
    pg.set_default_timeout(60_000)
    try:
        yield pg
    finally:
        context.close()
