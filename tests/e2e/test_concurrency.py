"""End to end: the app as a shared lab server. Six browser sessions upload six different tests at once; each sees
only its own C and peak, exactly as ``crashdash analyze --json`` gives them for its file. Then one session uploads a
large, slow file while another keeps switching pages: the slow upload lengthens that session's page switches by no
more than a few seconds.

Its own server (so the server's memory can be read from ``/proc``). The measured wait times and memory are written to
``tests/artifacts/concurrency.json`` and printed (``pytest -s``).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crashdash.synth import kelvin_test_file
from tests.e2e.browser_env import require_playwright

pytestmark = pytest.mark.e2e
playwright_sync = require_playwright()
expect = playwright_sync.expect

from tests.e2e.browser_helpers import assert_no_exception, go_to, open_app, wait_idle  # noqa: E402
from tests.e2e.conftest import (  # noqa: E402
    SERVER_START_TIMEOUT_S,
    free_port,
    start_server,
    stop_server,
    wait_healthy,
)

SESSIONS = 6
STALL_LIMIT_S = 10.0
"""Most the slow upload may lengthen another session's page switch [s] (its median while the slow file is read and
processed, against its median before): a few seconds, with room for a shared 2-core machine under other load."""

UPLOADER = '[data-testid="stFileUploaderDropzoneInput"]'


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def _test_files(folder: Path) -> list[Path]:
    """Six different tests: each its own mass, speed, stiffness and damping, so C and the peak differ."""
    paths = []
    for i in range(SESSIONS):
        path = folder / f"session{i}_kelvin.csv"
        path.write_text(kelvin_test_file(mass_kg=900.0 + 120.0 * i, impact_speed_kmh=30.0 + 4.0 * i,
                                         zeta=0.12 + 0.04 * i, f_hz=3.5 + 0.4 * i, seed=40 + i))
        paths.append(path)
    return paths


def _slow_file(folder: Path) -> Path:
    """A large test (a Kelvin pulse, then a quiet record to 60 s at 20 kHz: 1.2 M rows, 40 MB): seconds to read."""
    text = kelvin_test_file(duration_s=0.5, seed=99)
    last = float(text.rstrip().rsplit("\n", 1)[1].split(",")[0])
    quiet = "".join(f"{last + k * 5e-5:.7f},0.00000,0.00000,0.00000\n" for k in range(1, 1_190_000))
    path = folder / "slow_large_kelvin.csv"
    path.write_text(text + quiet)
    return path


def _cli_analyze(paths: list[Path]) -> dict[str, dict]:
    """``crashdash analyze --json`` on each file (run side by side)."""
    procs = {p.name: subprocess.Popen([sys.executable, "-m", "crashdash", "analyze", str(p), "--json"],
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE) for p in paths}
    out = {}
    for name, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr.decode(errors="replace")
        out[name] = json.loads(stdout)
    return out


def _results_json(page, tmp_path: Path) -> dict:
    """The session's own ``Results (JSON)`` download from the Report page (the ``analyze --json`` object)."""
    go_to(page, "report")
    button = page.locator('[data-testid="stDownloadButton"]').filter(has_text="Results (JSON)")
    with page.expect_download(timeout=120_000) as info:
        button.click()
    target = tmp_path / f"{time.monotonic_ns()}.json"
    info.value.save_as(str(target))
    return json.loads(target.read_text())


def _probe(page, url_path: str) -> float:
    """Seconds for one page switch of this session, from the click to the page drawn and the run over."""
    t0 = time.monotonic()
    go_to(page, url_path)
    return time.monotonic() - t0


def test_six_sessions_at_once_see_only_their_own_numbers_and_a_slow_upload_stalls_none(browser, tmp_path, artifacts):
    files = _test_files(tmp_path)
    slow = _slow_file(tmp_path)
    port = free_port()
    log = artifacts / "concurrency-server.log"
    proc = start_server(port, log)
    url = f"http://127.0.0.1:{port}"
    contexts = []
    try:
        wait_healthy(url, proc, SERVER_START_TIMEOUT_S, log)
        expected = _cli_analyze(files)

        def new_page():
            context = browser.new_context(viewport={"width": 1400, "height": 900})
            contexts.append(context)
            page = context.new_page()
            page.set_default_timeout(180_000)
            open_app(page, url)
            return page

        probe = new_page()  # also the first session: it pays the imports before the baseline is taken
        assert_no_exception(probe)
        pages = [new_page() for _ in files]
        rss_before = _rss_mb(proc.pid)

        # 1. Six sessions upload six different tests at once; each must end with its own test and its own numbers.
        started = {}
        for page, path in zip(pages, files, strict=True):
            page.locator(UPLOADER).set_input_files(str(path))
            started[path.name] = time.monotonic()
        active: dict[str, float] = {}
        deadline = time.monotonic() + 240.0
        while len(active) < len(files) and time.monotonic() < deadline:
            for page, path in zip(pages, files, strict=True):
                if path.name not in active and path.name in page.locator('[data-testid="stSidebar"]').inner_text():
                    active[path.name] = time.monotonic() - started[path.name]
            time.sleep(0.1)
        assert len(active) == len(files), f"sessions never showed their upload: {sorted(set(started) - set(active))}"
        seen = {}
        for page, path in zip(pages, files, strict=True):
            wait_idle(page, 180_000)
            assert_no_exception(page)
            got = _results_json(page, tmp_path)
            want = expected[path.name]
            assert got["mass_kg"] == pytest.approx(want["mass_kg"], rel=1e-12)
            assert got["max_crush_m"] == pytest.approx(want["max_crush_m"], rel=1e-9), path.name
            assert got["peak_decel_g"] == pytest.approx(want["peak_decel_g"], rel=1e-9), path.name
            seen[path.name] = (got["max_crush_m"], got["peak_decel_g"])
        assert len(set(seen.values())) == len(files)  # six different tests, six different answers
        for page, path in zip(pages, files, strict=True):  # and still each session's own test, after all that
            expect(page.locator('[data-testid="stSidebar"]')).to_contain_text(path.name)
        rss_six = _rss_mb(proc.pid)

        # 2. A slow upload (a 40 MB file) in one session; another session keeps switching pages meanwhile.
        before = [_probe(probe, "pulse" if i % 2 == 0 else "test-data") for i in range(4)]
        go_to(pages[0], "test-data")  # back from the Report page to the uploader
        pages[0].locator(UPLOADER).set_input_files(str(slow))
        t0 = time.monotonic()
        during: list[float] = []
        slow_done = None
        rss_peak = rss_six
        sidebar = pages[0].locator('[data-testid="stSidebar"]')
        while slow_done is None and time.monotonic() - t0 < 240.0:
            during.append(_probe(probe, "pulse" if len(during) % 2 == 0 else "test-data"))
            rss_peak = max(rss_peak, _rss_mb(proc.pid))
            if slow.name in sidebar.inner_text():
                slow_done = time.monotonic() - t0
        assert slow_done is not None, "the slow upload never became its session's test"
        assert during, "no page switch ran while the slow upload was processed"
        rss_end = _rss_mb(proc.pid)
        stall = statistics.median(during) - statistics.median(before)
        report = {
            "sessions": len(files) + 1,
            "six_at_once_wait_to_own_test_s": {k: round(v, 2) for k, v in sorted(active.items())},
            "slow_upload": {"file_mb": round(slow.stat().st_size / 2**20, 1), "active_after_s": round(slow_done, 2)},
            "other_session_page_switch_s": {"before_median": round(statistics.median(before), 2),
                                            "during_median": round(statistics.median(during), 2),
                                            "during_max": round(max(during), 2), "during_count": len(during)},
            "server_rss_mb": {"seven_sessions_on_the_sample": round(rss_before, 1),
                              "after_six_uploads": round(rss_six, 1), "peak_with_slow": round(rss_peak, 1),
                              "end": round(rss_end, 1)},
            "per_session_mb_six_uploads": round((rss_six - rss_before) / len(files), 1),
            "load_average_1min": round(os.getloadavg()[0], 2),
        }
        (artifacts / "concurrency.json").write_text(json.dumps(report, indent=2))
        print(json.dumps(report, indent=2))
        assert stall <= STALL_LIMIT_S, report
    finally:
        for context in contexts:
            context.close()
        stop_server(proc)
