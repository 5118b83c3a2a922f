"""The e2e suite's browser check: a missing Chromium skips the browser tests locally and fails them under CI."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.e2e.browser_env import missing_browser_reason, running_in_ci, skip_or_fail

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(("value", "expected"), [("true", True), ("TRUE", True), ("1", True), ("yes", True),
                                                 ("false", False), ("0", False), ("", False)])
def test_ci_is_read_from_the_environment_variable(value, expected):
    assert running_in_ci({"CI": value}) is expected


def test_no_ci_variable_is_not_ci():
    assert running_in_ci({}) is False


def test_a_missing_chromium_is_named_in_the_reason(tmp_path):
    reason = missing_browser_reason(tmp_path / "no-chromium")
    assert reason is not None and "no-chromium" in reason and "apt-get install -y chromium" in reason


def test_missing_browser_skips_locally():
    with pytest.raises(pytest.skip.Exception, match="no Chromium"):
        skip_or_fail("no Chromium here", ci=False)


def test_missing_browser_fails_under_ci():
    with pytest.raises(pytest.fail.Exception, match="CI=true"):
        skip_or_fail("no Chromium here", ci=True)


def _run_e2e_without_browser(ci: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "CI": ci, "CRASHDASH_CHROMIUM": "/nonexistent/chromium"}
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs",
                           "tests/e2e/test_browser.py::test_a_bad_file_shows_an_error_and_the_app_keeps_working"],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)


def test_the_e2e_suite_skips_without_chromium_on_a_developer_machine():
    run = _run_e2e_without_browser("")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "1 skipped" in run.stdout and "/nonexistent/chromium" in run.stdout


def test_the_e2e_suite_fails_without_chromium_under_ci():
    run = _run_e2e_without_browser("true")
    assert run.returncode != 0, run.stdout + run.stderr
    assert "CI=true but the browser tests cannot run" in run.stdout
