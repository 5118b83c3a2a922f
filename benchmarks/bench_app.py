"""Slider latency in the real browser: time from a ζ-slider key press to the redrawn Kelvin figure.

Starts ``streamlit run app.py`` on a free port, uploads a synthetic 20 kHz record (1 s, 20,000 samples per channel),
opens the Kelvin page in headless Debian Chromium, moves the ζ slider ``--moves`` times (one arrow key each, alternating
direction) and, for each move, measures in the page's clock from just before the key press until the live figure's
legend shows the new ζ (checked every animation frame, so the figure has been re-rendered by Plotly). Prints the
median and the spread. Goal: median ≤ 100 ms.

Also prints the server-side cost of one redraw of the whole live fragment (the Kelvin trial and the fragment's three
figures, each through ``st.plotly_chart``'s own conversion and JSON) measured in-process, and the load average (the
machine is shared: compare runs at a similar load).

    .venv/bin/python benchmarks/bench_app.py [--moves 25] [--duration-s 1.0]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from crashdash.synth import kelvin_test_file  # noqa: E402
from tests.e2e.conftest import CHROMIUM, CHROMIUM_ARGS, free_port, start_server, stop_server, wait_healthy  # noqa: E402

LEGEND = ".st-key-kelvin_live_figure .legendtext"


def server_side_cost(csv: Path, repeats: int = 30) -> float:
    """Median seconds of one slider redraw's Python work: the Kelvin trial and the live fragment's three figures,
    each converted and serialised as ``st.plotly_chart`` does (``return_figure_from_figure_or_data`` + JSON)."""
    import plotly.io as pio
    import plotly.tools

    from crashdash import figures, live
    from crashdash.analysis import analyze_record
    from crashdash.models.kelvin import kelvin_design_chart, kelvin_timing_chart
    from crashdash.readers import read_crash_file

    analysis = analyze_record(read_crash_file(csv))
    pulse, metrics = analysis.pulse, analysis.metrics
    sel = live.contact_window(pulse, metrics)
    chart = kelvin_design_chart()

    def shipped(fig) -> None:
        pio.to_json(plotly.tools.return_figure_from_figure_or_data(fig, validate_figure=True), validate=False)

    times = []
    for i in range(repeats):
        zeta = 0.2 + 0.001 * i
        t0 = time.perf_counter()
        trial = live.kelvin_trial(pulse, metrics, zeta=zeta, f_hz=5.0)
        shipped(figures.model_comparison_figure(pulse.time_s[sel], pulse.accel_mps2[sel], pulse.velocity_mps[sel],
                                                pulse.crush_m[sel], models={"Kelvin": trial.response},
                                                time_of_max_crush_s=metrics.time_of_max_crush_s, webgl=False))
        timing = kelvin_timing_chart(zeta)
        shipped(figures.kelvin_principle_figure(timing.tau, timing.accel, timing.velocity, timing.crush,
                                                tau_m=timing.tau_m, tau_f=timing.tau_f, zeta=zeta))
        shipped(figures.restitution_chart_figure(chart.zeta, chart.cor, zeta_marked=zeta,
                                                 measured_restitution=metrics.restitution))
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=25, help="slider moves to time (>= 20)")
    parser.add_argument("--duration-s", type=float, default=1.0, help="record length at 20 kHz [s]")
    args = parser.parse_args(argv)
    if not CHROMIUM.exists():
        print(f"no Chromium at {CHROMIUM}: install it (apt-get install -y chromium)")
        return 2
    from playwright.sync_api import expect, sync_playwright

    work = Path(tempfile.mkdtemp(prefix="crashdash-bench-"))
    csv = work / "bench_20khz.csv"
    csv.write_text(kelvin_test_file(fs_hz=20_000.0, duration_s=args.duration_s, seed=5))
    n_samples = sum(1 for line in csv.read_text().splitlines() if line and line[0] in "-0123456789")
    print(f"record: {csv.name}, 20 kHz, {n_samples} samples per channel")
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"server-side redraw (trial + 3 figures + JSON): {server_side_cost(csv) * 1000:.1f} ms median")

    port = free_port()
    log = work / "server.log"
    proc = start_server(port, log)
    url = f"http://127.0.0.1:{port}"
    latencies: list[float] = []
    try:
        wait_healthy(url, proc, 90.0, log)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            page.set_default_timeout(60_000)
            expect.set_options(timeout=60_000)
            app = page.locator('[data-testid="stApp"]')
            page.goto(url)
            expect(page.get_by_role("heading", name="Test data", level=1)).to_be_visible()
            expect(app).to_have_attribute("data-test-script-state", "notRunning")
            page.locator('[data-testid="stFileUploaderDropzoneInput"]').set_input_files(str(csv))
            expect(page.locator('[data-testid="stSidebar"]')).to_contain_text(csv.name)
            expect(app).to_have_attribute("data-test-script-state", "notRunning")
            page.locator('[data-testid="stSidebarNavLink"]').filter(has_text="Kelvin model").first.click()
            expect(page.get_by_role("heading", name="Kelvin model", level=1)).to_be_visible()
            expect(app).to_have_attribute("data-test-script-state", "notRunning")
            expect(page.locator(LEGEND).first).to_be_visible()
            thumb = page.locator('[data-testid="stSlider"]').filter(has_text="Damping ratio").get_by_role(
                "slider").first
            thumb.focus()
            for i in range(args.moves + 2):  # the first two moves warm up (not counted)
                old = page.evaluate(f"() => [...document.querySelectorAll('{LEGEND}')].map(e => e.textContent)"
                                    ".join('|')")
                page.evaluate("() => { window.__t0 = performance.now(); }")
                page.keyboard.press("ArrowRight" if i % 2 == 0 else "ArrowLeft")
                handle = page.wait_for_function(
                    """(old) => {
                        const now = [...document.querySelectorAll('%s')].map(e => e.textContent).join('|');
                        return now !== old && now.includes('ζ=') ? performance.now() - window.__t0 : false;
                    }""" % LEGEND, arg=old, polling="raf")
                ms = float(handle.json_value())
                if i >= 2:
                    latencies.append(ms)
                expect(app).to_have_attribute("data-test-script-state", "notRunning")
                page.wait_for_timeout(150)  # let the browser settle between moves
            browser.close()
    finally:
        stop_server(proc)
    latencies.sort()
    p90 = latencies[int(0.9 * (len(latencies) - 1))]
    print(f"slider → redrawn figure over {len(latencies)} moves: median {statistics.median(latencies):.0f} ms, "
          f"p90 {p90:.0f} ms, min {latencies[0]:.0f} ms, max {latencies[-1]:.0f} ms (goal: median ≤ 100 ms)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
