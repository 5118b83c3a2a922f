"""End to end: the Report page's download button delivers the report, and the report opens offline in Chromium."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

pytestmark = pytest.mark.e2e
playwright_sync = pytest.importorskip("playwright.sync_api", reason="playwright (python) is not installed")
expect = playwright_sync.expect

from tests.e2e.browser_helpers import assert_no_exception, open_app, wait_idle  # noqa: E402

SAMPLE = Path(__file__).resolve().parents[2] / "samples" / "synthetic_kelvin_pole_35kmh.csv"
FIGURES = 6  # pulse, force-deflection, Fig. 10, models, occupant, Fig. 8


def test_download_button_delivers_a_report_that_opens_offline(app_url, page, browser, tmp_path, artifacts):
    open_app(page, app_url)
    page.locator('[data-testid="stSidebarNavLink"]').filter(has_text="Report").first.click()
    expect(page.get_by_role("heading", name="Report", level=1)).to_be_visible()
    wait_idle(page)
    assert_no_exception(page)
    button = page.locator('[data-testid="stDownloadButton"]').filter(has_text="Download the HTML report")
    with page.expect_download(timeout=120_000) as info:
        button.click()
    download = info.value
    assert download.suggested_filename.endswith(".report.html")
    target = tmp_path / download.suggested_filename
    download.save_as(str(target))
    html = target.read_text(encoding="utf-8")
    assert html.startswith("<!DOCTYPE html>")
    assert hashlib.sha256(SAMPLE.read_bytes()).hexdigest() in html  # the active test is the bundled sample

    # Open the delivered file with the network cut off: it must draw every figure from what it carries.
    context = browser.new_context(viewport={"width": 900, "height": 1200}, offline=True)
    try:
        report = context.new_page()
        requests: list[str] = []
        errors: list[str] = []
        report.on("request", lambda r: requests.append(r.url))
        report.on("pageerror", lambda e: errors.append(str(e)))
        report.goto(target.as_uri())
        expect(report.locator(".js-plotly-plot .main-svg").first).to_be_visible(timeout=60_000)
        expect(report.locator(".js-plotly-plot")).to_have_count(FIGURES)
        assert errors == []
        assert [u for u in requests if not u.startswith(("file:", "data:", "blob:"))] == []
        report.screenshot(path=str(artifacts / "report-download.png"))
    finally:
        context.close()
