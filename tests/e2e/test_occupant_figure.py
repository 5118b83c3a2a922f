"""End to end, at 680 px: the occupant-vs-dummy figure's legend stays clear of its x-axis title.

Seen: at a chart width of 680 px the horizontal legend wrapped into three rows and lay on the axis title. NHTSA
test 7292 (samples/nhtsa-7292-taurus) is uploaded as its files; on the Occupant page the chart is brought to 680 px
by the window width, and the legend's and the axis title's boxes are measured in the drawn SVG.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.e2e.browser_env import require_playwright

pytestmark = pytest.mark.e2e
playwright_sync = require_playwright()
expect = playwright_sync.expect

from tests.e2e.browser_helpers import assert_no_exception, go_to, open_app, wait_idle  # noqa: E402

TAURUS = Path(__file__).resolve().parents[2] / "samples" / "nhtsa-7292-taurus"
WIDTH_PX = 680

_BOXES = """el => {
    const box = s => { const e = el.querySelector(s); if (!e) return null;
                       const b = e.getBoundingClientRect(); return {top: b.top, bottom: b.bottom, width: b.width}; };
    return {chart: box('.main-svg'), legend: box('.legend'), xtitle: box('.xtitle')};
}"""


def test_occupant_dummy_legend_clear_of_the_axis_title_at_680_px(app_url, page, artifacts):
    open_app(page, app_url)
    files = [str(TAURUS / "v07292.EV5"), *sorted(str(p) for p in (TAURUS / "channels").iterdir())]
    page.locator('[data-testid="stFileUploaderDropzoneInput"]').set_input_files(files)
    wait_idle(page, timeout_ms=180_000)
    expect(page.locator('[data-testid="stSidebar"]')).to_contain_text("v07292", timeout=120_000)
    go_to(page, "occupant")
    assert_no_exception(page)
    chart = page.locator('[data-testid="stPlotlyChart"]').filter(has_text="dummy chest X").first
    expect(chart.locator(".legend")).to_be_visible(timeout=180_000)
    # bring the chart to 680 px: the main column follows the window width (wide layout)
    for _ in range(3):
        width = chart.evaluate(_BOXES)["chart"]["width"]
        if abs(width - WIDTH_PX) <= 2:
            break
        size = page.viewport_size
        page.set_viewport_size({"width": int(size["width"] - (width - WIDTH_PX)), "height": size["height"]})
        page.wait_for_timeout(1500)  # Plotly relayouts on resize
    boxes = chart.evaluate(_BOXES)
    chart.screenshot(path=str(artifacts / "occupant-dummy-680px.png"))
    assert abs(boxes["chart"]["width"] - WIDTH_PX) <= 2, boxes
    assert boxes["legend"]["top"] >= boxes["xtitle"]["bottom"] + 4, boxes  # no overlap, a visible gap
    assert boxes["legend"]["bottom"] <= boxes["chart"]["bottom"], boxes  # the legend is not cut off
