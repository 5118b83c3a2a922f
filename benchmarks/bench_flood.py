"""Another session's page switches and the health check while one client floods ``rerun_script`` (issue 19 §4).

A client sending Streamlit ``rerun_script`` messages on its websocket as fast as it can stalls every other session.
This benchmark measures that, directly and through the example reverse proxy ``docker/nginx.conf``:

* the app: ``streamlit run app.py`` on loopback (a fresh server per case);
* the proxy: nginx with a configuration generated from ``docker/nginx.conf``, where only hosts, ports and paths are
  substituted (the upstream ``crashdash:8501`` becomes the app's loopback port, the listen ports free ones, the pid,
  log and temporary files go to a temporary folder, Debian's stream module is loaded when nginx has it as a module);
* the flooder: a separate process opening ``--connections`` websockets on ``/_stcore/stream`` from another loopback
  address (127.0.0.2, so nginx counts it as another client than the victim) and sending, over ``--flood-s``
  seconds, ``BackMsg`` ``rerun_script`` messages at ``--rate`` messages/s in all (0: as fast as it can). A message
  is what a browser sends first (its empty widget states and its context: time zone, locale, URL), or with
  ``--message minimal`` the smallest ``rerun_script`` there is;
* the victim: a Chromium session (Playwright) switching pages through the sidebar (Test data → Pulse → Kelvin model
  → ...), each switch timed from the click until the page's heading shows and its script run is over; and a poller
  timing ``GET /_stcore/health`` on the app itself (what the container's health check sees) every 0.5 s.

Cases: (a) no flood, direct; (b) flood, direct; (c) no flood, through nginx; (d) flood, through nginx. With
``--check-normal`` a browser session through nginx also uploads a test file and a 190 MB file and drags a slider
(several reruns a second), which the proxy's limits must leave alone.

    .venv/bin/python benchmarks/bench_flood.py [--cases abcd] [--flood-s 40] [--rate 800] [--connections 4]
        [--message browser|minimal] [--no-fast-reruns] [--check-normal] [--nginx-conf FILE]

``--no-fast-reruns`` runs the app as ``docker/nginx.conf`` says to run the container (Streamlit's
``runner.fastReruns`` off); without it, a flood stalls the app through the proxy as well. The numbers measured are in
the comments of ``docker/nginx.conf``.

Needs nginx (Debian: ``apt-get install nginx libnginx-mod-stream``) for cases (c) and (d), and Chromium.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

NGINX_CONF = ROOT / "docker" / "nginx.conf"
FLOOD_SOURCE_IP = "127.0.0.2"
"""Where the flooder connects from: another client address than the victim's browser (127.0.0.1)."""
SWITCH_PAGES = ("Pulse", "Kelvin model", "Test data")
SWITCH_TIMEOUT_S = 150.0
HEALTH_PERIOD_S = 0.5
HEALTH_TIMEOUT_S = 5.0


# --------------------------------------------------------------------------------------------------- the flooder
def rerun_message(kind: str, url: str) -> bytes:
    """One serialized ``BackMsg`` ``rerun_script``.

    Parameters
    ----------
    kind : ``"browser"``: what Chromium sends as a session's first message (empty widget states and its context;
        54 bytes for a loopback URL); ``"minimal"``: an empty ``rerun_script`` (2 bytes).
    url : the page URL the browser context names.
    """
    from streamlit.proto.BackMsg_pb2 import BackMsg

    msg = BackMsg()
    msg.rerun_script.SetInParent()
    if kind == "browser":
        msg.rerun_script.widget_states.SetInParent()
        ctx = msg.rerun_script.context_info
        ctx.timezone = "UTC"
        ctx.timezone_offset = 0
        ctx.locale = "en-US"
        ctx.url = url.rstrip("/") + "/"
        ctx.is_embedded = False
        ctx.color_scheme = "light"
    elif kind != "minimal":
        raise ValueError(f"unknown message kind {kind!r}")
    return msg.SerializeToString()


async def _flood(url: str, seconds: float, rate: float, connections: int, kind: str) -> dict[str, Any]:
    """Open ``connections`` websockets to ``url`` and send ``rerun_script`` at ``rate`` messages/s [1/s] in all
    (0: as fast as each connection takes them) for ``seconds`` [s]; the counts, as a dict."""
    from streamlit.proto.ForwardMsg_pb2 import ForwardMsg
    from tornado.httpclient import HTTPClientError, HTTPRequest
    from tornado.websocket import WebSocketClosedError, websocket_connect

    cookie = ""
    try:  # a crafted client fetches the page first, as a browser does (the XSRF cookie)
        req = urllib.request.Request(url + "/", headers={"User-Agent": "flood"})
        with urllib.request.urlopen(req, timeout=10) as resp:
            cookie = "; ".join(c.split(";", 1)[0] for c in resp.headers.get_all("Set-Cookie") or [])
    except (urllib.error.URLError, OSError):
        pass
    message = rerun_message(kind, url)
    ws_url = re.sub(r"^http", "ws", url) + "/_stcore/stream"
    counts: dict[str, Any] = {"message_bytes": len(message), "connected": 0, "refused": [], "sent": 0,
                                 "send_errors": 0, "runs_started": 0, "forward_msgs": 0, "closed_by_server": 0}
    sockets = []
    for _ in range(connections):
        request = HTTPRequest(ws_url, headers={"Origin": url, "Cookie": cookie}, network_interface=FLOOD_SOURCE_IP,
                              connect_timeout=10.0, request_timeout=10.0)
        try:
            sockets.append(await websocket_connect(request, subprotocols=["streamlit"],
                                                   max_message_size=512 * 2**20))
        except HTTPClientError as exc:
            counts["refused"].append(exc.code)
        except OSError as exc:
            counts["refused"].append(type(exc).__name__)
    counts["connected"] = len(sockets)
    print(json.dumps({"connected": len(sockets)}), flush=True)
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    t_end = t0 + seconds
    per_socket_rate = rate / max(1, len(sockets))

    async def reader(ws) -> None:
        while True:
            data = await ws.read_message()
            if data is None:
                if loop.time() < t_end:
                    counts["closed_by_server"] += 1
                return
            counts["forward_msgs"] += 1
            fwd = ForwardMsg()
            fwd.ParseFromString(data)
            if fwd.WhichOneof("type") == "new_session":  # sent at the start of every script run
                counts["runs_started"] += 1

    async def sender(ws) -> None:
        k = 0
        while (now := loop.time()) < t_end:
            if per_socket_rate > 0:
                due = t0 + k / per_socket_rate
                if due > now:
                    await asyncio.sleep(due - now)
                    continue
            try:
                await ws.write_message(message, binary=True)
            except WebSocketClosedError:
                counts["send_errors"] += 1
                return
            k += 1
            counts["sent"] += 1

    readers = [asyncio.ensure_future(reader(ws)) for ws in sockets]
    await asyncio.gather(*(sender(ws) for ws in sockets))
    counts["send_s"] = round(loop.time() - t0, 2)
    for ws in sockets:
        ws.close()
    await asyncio.wait(readers, timeout=5.0)
    return counts


def flood_main(argv: list[str]) -> int:
    """The flooder process: ``bench_flood.py flood URL --flood-s S --rate R --connections N --message KIND``."""
    parser = argparse.ArgumentParser(prog="bench_flood.py flood")
    parser.add_argument("url")
    parser.add_argument("--flood-s", type=float, default=40.0)
    parser.add_argument("--rate", type=float, default=800.0)
    parser.add_argument("--connections", type=int, default=4)
    parser.add_argument("--message", default="browser")
    args = parser.parse_args(argv)
    counts = asyncio.run(_flood(args.url, args.flood_s, args.rate, args.connections, args.message))
    print(json.dumps(counts), flush=True)
    return 0


# ------------------------------------------------------------------------------------------------------ nginx
def nginx_modules_dir(nginx: str) -> Path | None:
    """Where this nginx loads dynamic modules from (``--modules-path`` of ``nginx -V``), when it has one."""
    out = subprocess.run([nginx, "-V"], capture_output=True, text=True).stderr
    found = re.search(r"--modules-path=(\S+)", out)
    return Path(found.group(1)) if found else None


def _replace(text: str, old: str, new: str, count: int) -> str:
    """``text`` with ``old`` replaced by ``new``, which must occur exactly ``count`` times (the example changed?)."""
    if text.count(old) != count:
        raise RuntimeError(f"docker/nginx.conf: expected {count} x {old!r}, found {text.count(old)}")
    return text.replace(old, new)


def proxy_config(source: str, *, app_port: int, http_port: int, stream_port: int, prefix: Path,
                 modules_dir: Path | None) -> str:
    """``docker/nginx.conf`` for a loopback run: only hosts, ports and paths substituted.

    Parameters
    ----------
    source : the text of ``docker/nginx.conf``.
    app_port : the app's port on 127.0.0.1 (replaces ``crashdash:8501``).
    http_port, stream_port : the proxy's HTTP listen port (replaces 8080) and its stream layer's (replaces 8502).
    prefix : folder for nginx's pid, logs and temporary files.
    modules_dir : where nginx's dynamic modules are; the stream module is loaded from there when it exists.
    """
    text = _replace(source, "server crashdash:8501;", f"server 127.0.0.1:{app_port};", 1)
    text = _replace(text, "proxy_pass crashdash:8501;", f"proxy_pass 127.0.0.1:{app_port};", 1)
    text = _replace(text, "127.0.0.1:8502", f"127.0.0.1:{stream_port}", 2)
    text = _replace(text, "listen 8080;", f"listen 127.0.0.1:{http_port};", 1)
    module = modules_dir / "ngx_stream_module.so" if modules_dir else None
    if module is not None and module.exists():
        text = _replace(text, "# load_module modules/ngx_stream_module.so;", f"load_module {module};", 1)
    head = f"pid {prefix / 'nginx.pid'};\nerror_log {prefix / 'error.log'} warn;\n"
    temp = "".join(f"    {name}_temp_path {prefix / name};\n" for name in ("client_body", "proxy", "fastcgi",
                                                                          "uwsgi", "scgi"))
    text = _replace(text, "\nhttp {\n", f"\nhttp {{\n    access_log {prefix / 'access.log'};\n{temp}", 1)
    return head + text


def start_nginx(nginx: str, conf: Path, prefix: Path) -> subprocess.Popen:
    """Check ``conf`` (``nginx -t``) and run nginx on it in the foreground (the caller stops it)."""
    base = [nginx, "-p", str(prefix), "-c", str(conf), "-e", str(prefix / "error.log")]
    check = subprocess.run(base + ["-t"], capture_output=True, text=True)
    if check.returncode != 0:
        raise RuntimeError(f"nginx -t failed:\n{check.stderr}")
    return subprocess.Popen(base + ["-g", "daemon off;"], stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)


def serve_through_proxy(args: argparse.Namespace, app_port: int, http_port: int, stream_port: int,
                        case_dir: Path) -> tuple[subprocess.Popen, str]:
    """nginx in front of the app on ``app_port``, on a configuration generated from ``args.nginx_conf``, once its
    health answers: (the nginx process, the proxy's base URL)."""
    conf = case_dir / "nginx.conf"
    conf.write_text(proxy_config(args.nginx_conf.read_text(), app_port=app_port, http_port=http_port,
                                 stream_port=stream_port, prefix=case_dir, modules_dir=nginx_modules_dir(args.nginx)))
    proxy = start_nginx(args.nginx, conf, case_dir)
    front = f"http://127.0.0.1:{http_port}"
    wait_url(front + "/_stcore/health", 30.0)
    return proxy, front


def wait_url(url: str, timeout_s: float) -> None:
    """Wait until ``url`` answers 200 (e.g. the app's health through the proxy) [s]."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=2) as resp:
                if resp.status == 200:
                    return
        except (urllib.error.URLError, OSError):
            pass
        time.sleep(0.2)
    raise RuntimeError(f"{url} did not answer in {timeout_s:.0f} s")


# ------------------------------------------------------------------------------------------------ the victim
class HealthPoller(threading.Thread):
    """``GET /_stcore/health`` every :data:`HEALTH_PERIOD_S` s; each answer's latency [s] (``None``: timed out
    after :data:`HEALTH_TIMEOUT_S` s or failed), with the monotonic time it was asked."""

    def __init__(self, url: str) -> None:
        super().__init__(daemon=True)
        self.url = url + "/_stcore/health"
        self.samples: list[tuple[float, float | None]] = []
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            t = time.monotonic()
            try:
                with urllib.request.urlopen(self.url, timeout=HEALTH_TIMEOUT_S) as resp:
                    resp.read()
                    latency: float | None = time.monotonic() - t if resp.status == 200 else None
            except (urllib.error.URLError, OSError):
                latency = None
            self.samples.append((t, latency))
            self.stop.wait(max(0.0, HEALTH_PERIOD_S - (time.monotonic() - t)))

    def between(self, t0: float, t1: float) -> list[float | None]:
        """Latencies [s] of the polls asked between ``t0`` and ``t1`` (monotonic [s])."""
        return [lat for t, lat in self.samples if t0 <= t <= t1]


def switch_page(page, title: str, timeout_s: float) -> float | None:
    """Click ``title`` in the sidebar navigation; the time [s] until its heading shows and its run is over, or
    ``None`` when that took longer than ``timeout_s``."""
    from playwright.sync_api import expect

    t = time.monotonic()
    try:
        page.locator('[data-testid="stSidebarNavLink"]').filter(has_text=title).first.click(
            timeout=timeout_s * 1000)
        left_ms = max(1.0, (timeout_s - (time.monotonic() - t)) * 1000)
        expect(page.get_by_role("heading", name=title, level=1)).to_be_visible(timeout=left_ms)
        left_ms = max(1.0, (timeout_s - (time.monotonic() - t)) * 1000)
        expect(page.locator('[data-testid="stApp"]')).to_have_attribute("data-test-script-state", "notRunning",
                                                                        timeout=left_ms)
    except AssertionError:
        return None
    except Exception as exc:  # Playwright's TimeoutError of the click
        if type(exc).__name__ == "TimeoutError":
            return None
        raise
    return time.monotonic() - t


def app_env(args: argparse.Namespace) -> dict[str, str]:
    """The app's environment for this run: Streamlit's fast reruns off with ``--no-fast-reruns``."""
    return {"STREAMLIT_RUNNER_FAST_RERUNS": "false"} if args.no_fast_reruns else {}


@dataclass
class CaseResult:
    """What one case measured (times [s])."""

    name: str
    switches: list[float | None] = field(default_factory=list)
    health: list[float | None] = field(default_factory=list)
    load: tuple[float, float] = (0.0, 0.0)
    flood: dict[str, Any] | None = None
    window_s: float = 0.0


def _stats(values: list[float | None]) -> str:
    done = [v for v in values if v is not None]
    missed = len(values) - len(done)
    if not done:
        return f"n={len(values)}, all timed out"
    return (f"n={len(values):3d} median {statistics.median(done):6.2f} max {max(done):6.2f}"
            f"{f' timeouts {missed}' if missed else ''}")


def run_case(name: str, *, flood: bool, proxied: bool, args: argparse.Namespace, work: Path,
             browser) -> CaseResult:
    """One case: a fresh app (and proxy), the victim's session warmed up on every page it switches to, then page
    switches for ``args.flood_s`` s (with the flood in the flood cases)."""
    from tests.e2e.browser_helpers import go_to, open_app
    from tests.e2e.conftest import free_port, start_server, stop_server, wait_healthy

    case_dir = work / name
    case_dir.mkdir()
    os.chmod(case_dir, 0o755)  # nginx's workers (user nobody when started as root) use its temp folders
    app_port = free_port()
    app_url = f"http://127.0.0.1:{app_port}"
    app = start_server(app_port, case_dir / "server.log", env=app_env(args))
    proxy: subprocess.Popen | None = None
    result = CaseResult(name)
    poller = HealthPoller(app_url)
    flooder: subprocess.Popen | None = None
    try:
        wait_healthy(app_url, app, 120.0, case_dir / "server.log")
        front = app_url
        if proxied:
            proxy, front = serve_through_proxy(args, app_port, free_port(), free_port(), case_dir)
        context = browser.new_context(viewport={"width": 1400, "height": 1000})
        page = context.new_page()
        page.set_default_timeout(120_000)
        open_app(page, front)
        for title in SWITCH_PAGES:  # the first visit of a page computes its analysis cold: not what is measured
            go_to(page, {"Pulse": "pulse", "Kelvin model": "kelvin", "Test data": "test-data"}[title])
        poller.start()
        time.sleep(2.0)
        load0 = os.getloadavg()[0]
        if flood:
            flooder = subprocess.Popen(
                [sys.executable, str(Path(__file__).resolve()), "flood", front, "--flood-s", str(args.flood_s),
                 "--rate", str(args.rate), "--connections", str(args.connections), "--message", args.message],
                cwd=ROOT, stdout=subprocess.PIPE, text=True)
            assert flooder.stdout is not None
            print(f"  [{name}] flooder: {flooder.stdout.readline().strip()}", flush=True)
        t0 = time.monotonic()
        k = 0
        while time.monotonic() - t0 < args.flood_s:
            took = switch_page(page, SWITCH_PAGES[k % len(SWITCH_PAGES)], SWITCH_TIMEOUT_S)
            result.switches.append(took)
            k += 1
            print(f"  [{name}] t={time.monotonic() - t0:5.1f} s switch to {SWITCH_PAGES[(k - 1) % 3]}: "
                  f"{'timeout' if took is None else f'{took:.2f} s'}", flush=True)
        t1 = time.monotonic()
        result.window_s = t1 - t0
        result.health = poller.between(t0, t1)
        result.load = (load0, os.getloadavg()[0])
        if flooder is not None:
            out, _ = flooder.communicate(timeout=120)
            result.flood = json.loads(out.strip().splitlines()[-1])
        context.close()
    finally:
        poller.stop.set()
        if flooder is not None and flooder.poll() is None:
            flooder.kill()
            flooder.wait()
        if proxy is not None:
            stop_server(proxy, signal.SIGQUIT)
        stop_server(app)
    return result


def check_normal_use(args: argparse.Namespace, work: Path, browser) -> list[str]:
    """Through nginx: a test file upload, a 190 MB upload, a slider moved several steps a second, page switches;
    the lines to print (raises when one fails)."""
    from playwright.sync_api import expect

    from tests.e2e.browser_helpers import assert_no_exception, go_to, move_slider, open_app
    from tests.e2e.conftest import free_port, start_server, stop_server, wait_healthy

    case_dir = work / "normal"
    case_dir.mkdir()
    os.chmod(case_dir, 0o755)
    app_port, http_port, stream_port = free_port(), free_port(), free_port()
    app = start_server(app_port, case_dir / "server.log", env=app_env(args))
    proxy: subprocess.Popen | None = None
    lines = []
    try:
        wait_healthy(f"http://127.0.0.1:{app_port}", app, 120.0, case_dir / "server.log")
        proxy, front = serve_through_proxy(args, app_port, http_port, stream_port, case_dir)
        context = browser.new_context(viewport={"width": 1400, "height": 1000})
        page = context.new_page()
        page.set_default_timeout(180_000)
        open_app(page, front)
        uploader = page.locator('[data-testid="stFileUploaderDropzoneInput"]').last
        sample = ROOT / "samples" / "synthetic_kelvin_pole_35kmh.csv"
        small = case_dir / "uploaded_through_proxy.csv"
        shutil.copyfile(sample, small)
        with page.expect_response(lambda r: "/_stcore/upload_file" in r.url) as resp:
            uploader.set_input_files(str(small))
        expect(page.locator('[data-testid="stSidebar"]')).to_contain_text(small.name)
        lines.append(f"upload {small.stat().st_size / 1e3:.0f} kB: HTTP {resp.value.status}, test loaded")
        big = case_dir / "big_190mb.zip"  # not a zip: the app refuses it after the upload, quickly
        with big.open("wb") as fh:
            for _ in range(190):
                fh.write(os.urandom(2**20))
        t = time.monotonic()
        with page.expect_response(lambda r: "/_stcore/upload_file" in r.url, timeout=300_000) as resp:
            page.locator('[data-testid="stFileUploaderDropzoneInput"]').last.set_input_files(str(big))
        status = resp.value.status
        lines.append(f"upload {big.stat().st_size / 2**20:.0f} MiB: HTTP {status} in {time.monotonic() - t:.1f} s")
        if not 200 <= status < 300:  # Streamlit answers an upload with 204
            raise RuntimeError(f"the 190 MiB upload through the proxy answered HTTP {status}")
        go_to(page, "kelvin")
        t = time.monotonic()
        move_slider(page, "Damping ratio", "ArrowRight", times=16, watch_metric="NRMSE acceleration")
        lines.append(f"Kelvin slider, 16 steps pressed at once: metric updated, no exception "
                     f"({time.monotonic() - t:.1f} s)")
        for title in ("pulse", "occupant", "test-data"):
            go_to(page, title)
        assert_no_exception(page)
        lines.append("page switches through the proxy: no exception")
        context.close()
        log = (case_dir / "error.log").read_text(errors="replace")
        lines.append(f"nginx error.log: {sum('limiting' in ln for ln in log.splitlines())} limiting lines")
    finally:
        if proxy is not None:
            stop_server(proxy, signal.SIGQUIT)
        stop_server(app)
    return lines


CASES = {"a": ("no flood, direct", False, False), "b": ("flood, direct", True, False),
         "c": ("no flood, nginx", False, True), "d": ("flood, nginx", True, True)}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["flood"]:
        return flood_main(argv[1:])
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="abcd", help="which of a b c d to run")
    parser.add_argument("--flood-s", type=float, default=40.0, help="flood duration and measuring window [s]")
    parser.add_argument("--rate", type=float, default=800.0, help="flood rate over all connections [1/s]; 0: max")
    parser.add_argument("--connections", type=int, default=4, help="websockets the flooder opens")
    parser.add_argument("--message", choices=("browser", "minimal"), default="browser")
    parser.add_argument("--no-fast-reruns", action="store_true",
                        help="run the app with runner.fastReruns off (STREAMLIT_RUNNER_FAST_RERUNS=false)")
    parser.add_argument("--check-normal", action="store_true", help="also check normal use through nginx")
    parser.add_argument("--nginx", default=shutil.which("nginx") or "/usr/sbin/nginx")
    parser.add_argument("--nginx-conf", type=Path, default=NGINX_CONF,
                        help="the proxy configuration to measure (default docker/nginx.conf)")
    args = parser.parse_args(argv)
    from tests.e2e.conftest import CHROMIUM, CHROMIUM_ARGS

    if not CHROMIUM.exists():
        print(f"no Chromium at {CHROMIUM}")
        return 2
    if any(CASES[c][2] for c in args.cases) or args.check_normal:
        if not Path(args.nginx).exists():
            print(f"no nginx at {args.nginx}: apt-get install nginx libnginx-mod-stream")
            return 2
    from playwright.sync_api import expect, sync_playwright

    expect.set_options(timeout=120_000)
    work = Path(tempfile.mkdtemp(prefix="crashdash-flood-"))
    os.chmod(work, 0o755)
    print(f"flood {args.rate:g} msg/s ({'max' if not args.rate else 'target'}) over {args.connections} websockets "
          f"for {args.flood_s:g} s, {args.message} message; runner.fastReruns "
          f"{'off' if args.no_fast_reruns else 'on (default)'}; proxy {args.nginx_conf.name}; "
          f"load {os.getloadavg()[0]:.2f}", flush=True)
    results = []
    normal: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        try:
            for c in args.cases:
                label, flood, proxied = CASES[c]
                print(f"case ({c}) {label}", flush=True)
                results.append(run_case(f"{c}", flood=flood, proxied=proxied, args=args, work=work,
                                        browser=browser))
            print_results(results, args)
            if args.check_normal:
                normal = check_normal_use(args, work, browser)
        finally:
            browser.close()
    for line in normal:
        print(f"normal use through nginx: {line}")
    return 0


def print_results(results: list[CaseResult], args: argparse.Namespace) -> None:
    """The table: page switch and health latency per case [s], the load average beside them, the flood's counts."""
    print(f"\npage switch and health latency [s] over each {args.flood_s:g} s window; load average 1 min "
          f"(start/end of the window) on {os.cpu_count()} cores")
    for r in results:
        label = CASES[r.name][0]
        print(f"({r.name}) {label:17s} load {r.load[0]:5.2f}/{r.load[1]:5.2f}")
        print(f"    page switch: {_stats(r.switches)}")
        print(f"    health     : {_stats(r.health)}")
        if r.flood:
            f = r.flood
            print(f"    flood: {f['connected']} websockets open (refused: {f['refused'] or 'none'}), "
                  f"{f['sent']} messages of {f['message_bytes']} B sent in {f['send_s']} s "
                  f"({float(f['sent']) / max(1e-9, float(f['send_s'])):.0f}/s), runs started for the flooder "
                  f"{f['runs_started']}, closed by the server {f['closed_by_server']}")


if __name__ == "__main__":
    raise SystemExit(main())
