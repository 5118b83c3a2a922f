"""Server memory over uploads (issue 19 §4: the uploader kept every file; the server was not bounded).

Starts ``streamlit run app.py`` (from ``--app-dir``, default this checkout) with ``CRASHDASH_APP_CACHE_MB`` set and
drives it with headless Chromium. Two modes:

* one session (the default): ``--uploads`` different synthetic CSV files of about ``--mb`` MB each through the Test
  data uploader in one browser session (``--cache-mb`` default 64, so the bounded cache is not what grows);
* ``--sessions N``: N separate browser sessions, ``--concurrent K`` at a time (default 1: one after another), each
  opens the app, uploads its own file, visits the Pulse and Kelvin pages and closes; then the server is left alone
  for ``--settle-s`` seconds (``--cache-mb`` default 512, the Docker image's).

It prints the server's resident memory (VmRSS of the streamlit process, from /proc) and, in the sessions mode, what
the server holds, asked inside the server process by a probe this script starts it with (a thread that answers a
request file; no endpoint): the app cache's own total (``app_cache().total_bytes``), Streamlit's live and stored
(disconnected) sessions, the bytes of its uploaded-file and media stores, and with ``--trim`` the RSS after
``malloc_trim(0)`` (what is allocator slack rather than live objects); ``--tracemalloc`` adds the traced Python
total and the top allocation sites. Extra server environment: ``--env NAME=VALUE`` (e.g. ``MALLOC_ARENA_MAX=2``).

    .venv/bin/python benchmarks/bench_app_memory.py [--uploads 12] [--mb 8] [--app-dir DIR]
    .venv/bin/python benchmarks/bench_app_memory.py --sessions 30 --mb 20 [--concurrent 5] [--settle-s 300]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
import tracemalloc
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from crashdash.synth import kelvin_test_file  # noqa: E402
from tests.e2e.conftest import CHROMIUM, CHROMIUM_ARGS, free_port, stop_server, wait_healthy  # noqa: E402

MIB = 2**20


def rss_mb(pid: int | None = None) -> float:
    """Resident memory of process ``pid`` (this one by default) [MiB]."""
    for line in Path(f"/proc/{pid or 'self'}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


# ---------------------------------------------------------------------------------------------------- the probe


def _stat_bytes(manager: Any) -> int:
    """Bytes a Streamlit store reports in its ``get_stats()`` (uploaded files, media files)."""
    try:
        return sum(int(s.byte_length) for stats in manager.get_stats().values() for s in stats)
    except Exception:  # noqa: BLE001 - a private API: report nothing rather than fail
        return -1


def server_report(*, trim: bool, trace: bool) -> dict[str, Any]:
    """What the server process holds now (run inside it, by the probe thread)."""
    report: dict[str, Any] = {"rss_mib": rss_mb()}
    try:
        from streamlit import runtime

        rt = runtime.get_instance()
        mgr: Any = rt._session_mgr  # noqa: SLF001 - a benchmark's look inside; no public API says this
        report["sessions_active"] = len(mgr.list_active_sessions())
        report["sessions_stored"] = len(getattr(mgr._session_storage, "_cache", {}))  # noqa: SLF001
        report["uploaded_mib"] = _stat_bytes(rt._uploaded_file_mgr) / MIB  # noqa: SLF001
        report["media_mib"] = _stat_bytes(rt.media_file_mgr._storage) / MIB  # noqa: SLF001
        sessions = [i.session for i in mgr.list_active_sessions()]
        sessions += [i.session for i in mgr._session_storage.list()]  # noqa: SLF001
        memcache = sys.modules.get("pages._memcache")
        if memcache is not None:
            shelves = []
            for session in sessions:
                try:
                    shelves.append(session.session_state["shelf"])
                except (KeyError, AttributeError):
                    continue
            report["shelves_mib"] = sum(memcache.deep_nbytes(s) for s in shelves) / MIB
    except Exception as exc:  # noqa: BLE001
        report["sessions_error"] = repr(exc)
    memcache = sys.modules.get("pages._memcache")
    if memcache is not None:
        cache = memcache.app_cache()
        report["cache_mib"] = cache.total_bytes / MIB
        report["cache_values"] = len(cache)
    gc.collect()
    report["app_sessions_alive"] = sum(type(o).__name__ == "AppSession" for o in gc.get_objects())
    report["rss_after_gc_mib"] = rss_mb()
    if trim:
        from pages._memcache import trim_allocator  # the app's own (glibc malloc_trim(0))

        trim_allocator()
        report["rss_after_trim_mib"] = rss_mb()
    if trace and tracemalloc.is_tracing():
        snap = tracemalloc.take_snapshot()
        stats = snap.statistics("lineno")
        report["traced_mib"] = sum(s.size for s in stats) / MIB
        report["traced_top"] = [f"{s.size / MIB:8.1f} MiB {s.count:7d} {s.traceback[0]}" for s in stats[:12]]
    return report


def _probe_loop(folder: Path, trace: bool) -> None:
    request, answer = folder / "request", folder / "answer.json"
    while True:
        if request.exists():
            what = request.read_text()
            request.unlink()
            try:
                data = server_report(trim="trim" in what, trace=trace)
            except Exception as exc:  # noqa: BLE001
                data = {"error": repr(exc)}
            tmp = answer.with_suffix(".tmp")
            tmp.write_text(json.dumps(data))
            tmp.replace(answer)
        time.sleep(0.2)


def serve(folder: Path, streamlit_args: list[str], *, trace: bool) -> int:
    """Run Streamlit in this process with the probe thread answering requests in ``folder``."""
    if trace:
        tracemalloc.start(1)
    threading.Thread(target=_probe_loop, args=(folder, trace), daemon=True, name="memory-probe").start()
    from streamlit.web import cli

    sys.argv = ["streamlit", *streamlit_args]
    return int(cli.main() or 0)


def ask(folder: Path, *, trim: bool = False, timeout_s: float = 60.0) -> dict[str, Any]:
    """The server's :func:`server_report` (asked through the probe's request file)."""
    answer = folder / "answer.json"
    answer.unlink(missing_ok=True)
    (folder / "request").write_text("trim" if trim else "plain")
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if answer.exists():
            return json.loads(answer.read_text())
        time.sleep(0.2)
    return {"error": "no answer"}


def report_line(label: str, data: dict[str, Any]) -> str:
    """One printed line of a :func:`server_report`."""
    parts = [f"{label:>18}: RSS {data.get('rss_mib', float('nan')):7.1f} MiB"]
    if "rss_after_trim_mib" in data:
        parts.append(f"after gc {data['rss_after_gc_mib']:7.1f}, then malloc_trim {data['rss_after_trim_mib']:7.1f}")
    if "cache_mib" in data:
        parts.append(f"cache {data['cache_mib']:6.1f} MiB/{data['cache_values']:3d}")
    if "sessions_active" in data:
        parts.append(f"sessions {data['sessions_active']} live {data['sessions_stored']} stored "
                     f"{data['app_sessions_alive']} alive; uploads {data['uploaded_mib']:.1f} "
                     f"media {data['media_mib']:.1f} shelves {data.get('shelves_mib', 0.0):.1f} MiB")
    if "traced_mib" in data:
        parts.append(f"traced {data['traced_mib']:.1f} MiB")
    parts.append(f"load {os.getloadavg()[0]:.2f}")
    return "; ".join(parts)


# ---------------------------------------------------------------------------------------------------- the client


def _files(work: Path, n: int, mb: float) -> list[Path]:
    duration = max(0.3, mb / 0.72)  # ~0.72 MB per second of record at 20 kHz (four columns)
    files = []
    for i in range(n):
        path = work / f"upload_{i:02d}.csv"
        path.write_text(kelvin_test_file(fs_hz=20_000.0, duration_s=duration, seed=100 + i, mass_kg=900.0 + i))
        files.append(path)
    return files


def _wave(browser: Any, url: str, paths: list[Path]) -> None:
    """Sessions side by side, one per file: open the app, upload, visit Pulse and Kelvin, close."""
    from tests.e2e.browser_helpers import go_to, open_app, wait_idle
    from playwright.sync_api import expect

    contexts = [browser.new_context(viewport={"width": 1400, "height": 1000}) for _ in paths]
    pages = [c.new_page() for c in contexts]
    for page in pages:
        page.set_default_timeout(180_000)
    for page in pages:
        open_app(page, url)
    for page, path in zip(pages, paths):  # every upload on its way before waiting for any
        page.locator('[data-testid="stFileUploaderDropzoneInput"]').last.set_input_files(str(path))
    for page, path in zip(pages, paths):
        expect(page.locator('[data-testid="stSidebar"]')).to_contain_text(path.name, timeout=180_000)
        wait_idle(page, timeout_ms=180_000)
    for target in ("pulse", "kelvin"):
        for page in pages:
            go_to(page, target)
    for context in contexts:
        context.close()


def run_sessions(args: argparse.Namespace) -> int:
    """The ``--sessions`` mode."""
    from playwright.sync_api import expect, sync_playwright

    work = Path(tempfile.mkdtemp(prefix="crashdash-mem-"))
    files = _files(work, args.sessions, args.mb)
    cache_mb = 512.0 if args.cache_mb is None else args.cache_mb
    extra = dict(item.split("=", 1) for item in args.env)
    print(f"{args.sessions} sessions, {args.concurrent} at a time, files of {files[0].stat().st_size / 1e6:.1f} MB; "
          f"CRASHDASH_APP_CACHE_MB={cache_mb:g}; env {extra or '-'}; load {os.getloadavg()[0]:.2f}", flush=True)
    port, log = free_port(), work / "server.log"
    env = {**os.environ, **extra, "CRASHDASH_APP_CACHE_MB": str(cache_mb),
           "PYTHONPATH": os.pathsep.join([str(args.app_dir), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--serve", str(work)]
    if args.tracemalloc:
        cmd.append("--tracemalloc")
    cmd += ["--", "run", str(args.app_dir / "app.py"), "--server.port", str(port), "--server.headless", "true",
            "--server.address", "127.0.0.1", "--browser.gatherUsageStats", "false", "--server.fileWatcherType",
            "none"]
    proc = subprocess.Popen(cmd, cwd=args.app_dir, stdout=log.open("w"), stderr=subprocess.STDOUT, env=env)
    url = f"http://127.0.0.1:{port}"
    rows: list[tuple[str, dict[str, Any]]] = []

    def note(label: str, *, trim: bool = False) -> None:
        rows.append((label, ask(work, trim=trim)))
        print(report_line(*rows[-1]), flush=True)

    try:
        wait_healthy(url, proc, 120.0, log)
        time.sleep(1.0)
        note("started")
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
            expect.set_options(timeout=180_000)
            for start in range(0, len(files), args.concurrent):
                wave = files[start:start + args.concurrent]
                _wave(browser, url, wave)
                time.sleep(1.0)
                note(f"session {start + len(wave)}" if args.concurrent == 1 else
                     f"sessions {start + 1}-{start + len(wave)}")
            browser.close()
        t0 = time.monotonic()
        step = max(1.0, min(60.0, args.settle_s / 5))
        while time.monotonic() - t0 < args.settle_s:
            time.sleep(min(step, max(0.0, args.settle_s - (time.monotonic() - t0))))
            note(f"closed +{time.monotonic() - t0:.0f} s")
        note("settled", trim=args.trim)
        if args.tracemalloc:
            for line in rows[-1][1].get("traced_top", []):
                print("   ", line)
    finally:
        stop_server(proc)
    sessions = [d["rss_mib"] for label, d in rows if label.startswith("session")]
    print(f"RSS started {rows[0][1]['rss_mib']:.0f} MiB; after sessions min {min(sessions):.0f} max "
          f"{max(sessions):.0f} last {sessions[-1]:.0f}; settled {rows[-1][1]['rss_mib']:.0f} MiB; cache "
          f"{rows[-1][1].get('cache_mib', float('nan')):.0f} MiB; load {os.getloadavg()[0]:.2f}")
    return 0


def run_one_session(args: argparse.Namespace) -> int:
    """The default mode: ``--uploads`` files in one browser session."""
    from playwright.sync_api import expect, sync_playwright

    work = Path(tempfile.mkdtemp(prefix="crashdash-mem-"))
    files = _files(work, args.uploads, args.mb)
    cache_mb = 64.0 if args.cache_mb is None else args.cache_mb
    print(f"{args.uploads} files of {files[0].stat().st_size / 1e6:.1f} MB; app {args.app_dir}; "
          f"CRASHDASH_APP_CACHE_MB={cache_mb:g}; load {os.getloadavg()[0]:.2f}")
    port = free_port()
    log = work / "server.log"
    env = {**os.environ, "CRASHDASH_APP_CACHE_MB": str(cache_mb),
           "PYTHONPATH": os.pathsep.join([str(args.app_dir), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, "-m", "streamlit", "run", str(args.app_dir / "app.py"), "--server.port", str(port),
           "--server.headless", "true", "--server.address", "127.0.0.1", "--browser.gatherUsageStats", "false",
           "--server.fileWatcherType", "none"]
    proc = subprocess.Popen(cmd, cwd=args.app_dir, stdout=log.open("w"), stderr=subprocess.STDOUT, env=env)
    url = f"http://127.0.0.1:{port}"
    rows = []
    try:
        wait_healthy(url, proc, 120.0, log)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.set_default_timeout(120_000)
            expect.set_options(timeout=120_000)
            app = page.locator('[data-testid="stApp"]')
            page.goto(url)
            expect(page.get_by_role("heading", name="Test data", level=1)).to_be_visible()
            expect(app).to_have_attribute("data-test-script-state", "notRunning")
            time.sleep(2.0)
            rows.append(("before", rss_mb(proc.pid)))
            print(f"{'before':>16}: server RSS {rows[-1][1]:7.1f} MiB (as measured)", flush=True)
            for path in files:
                page.locator('[data-testid="stFileUploaderDropzoneInput"]').last.set_input_files(str(path))
                expect(page.locator('[data-testid="stSidebar"]')).to_contain_text(path.name)
                expect(app).to_have_attribute("data-test-script-state", "notRunning")
                time.sleep(1.0)
                rows.append((path.name, rss_mb(proc.pid)))
                print(f"{path.name:>16}: server RSS {rows[-1][1]:7.1f} MiB (as measured)", flush=True)
            browser.close()
        time.sleep(2.0)
        rows.append(("browser closed", rss_mb(proc.pid)))
    finally:
        stop_server(proc)
    for label, mb in rows:
        print(f"{label:>16}: server RSS {mb:7.1f} MiB")
    grown = rows[-2][1] - rows[0][1]
    print(f"growth over {args.uploads} uploads: {grown:.0f} MiB ({grown / args.uploads:.1f} MiB per upload of "
          f"{files[0].stat().st_size / 2**20:.1f} MiB); load {os.getloadavg()[0]:.2f}")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--serve"]:  # the server side: streamlit with the probe (started by run_sessions)
        rest = argv[2:]
        trace = rest[:1] == ["--tracemalloc"]
        rest = rest[1:] if trace else rest
        return serve(Path(argv[1]), rest[1:] if rest[:1] == ["--"] else rest, trace=trace)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--uploads", type=int, default=12, help="uploads in one session (the default mode)")
    parser.add_argument("--sessions", type=int, default=0, help="separate sessions, each with one upload")
    parser.add_argument("--concurrent", type=int, default=1, help="sessions at a time (with --sessions)")
    parser.add_argument("--settle-s", type=float, default=300.0, help="idle time after the last session [s]")
    parser.add_argument("--mb", type=float, default=None, help="approximate size of each file [MB] (8; 20 with "
                        "--sessions)")
    parser.add_argument("--cache-mb", type=float, default=None, help="CRASHDASH_APP_CACHE_MB (64; 512 with "
                        "--sessions)")
    parser.add_argument("--env", action="append", default=[], metavar="NAME=VALUE", help="extra server environment")
    parser.add_argument("--trim", action="store_true", help="also report the RSS after malloc_trim(0) at the end")
    parser.add_argument("--tracemalloc", action="store_true", help="trace Python allocations in the server")
    parser.add_argument("--app-dir", type=Path, default=ROOT, help="checkout whose app.py is served")
    args = parser.parse_args(argv)
    if args.mb is None:
        args.mb = 20.0 if args.sessions else 8.0
    if not CHROMIUM.exists():
        print(f"no Chromium at {CHROMIUM}")
        return 2
    return run_sessions(args) if args.sessions else run_one_session(args)


if __name__ == "__main__":
    raise SystemExit(main())
