"""Whether the browser tests can run here, and what happens when they cannot (skip locally, fail under CI).

Kept free of Playwright imports so that the decision itself works where Playwright is missing.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType

import pytest

CHROMIUM = Path(os.environ.get("CRASHDASH_CHROMIUM", "/usr/bin/chromium"))
"""Debian's Chromium (``CRASHDASH_CHROMIUM`` overrides the path)."""


def running_in_ci(environ: Mapping[str, str] | None = None) -> bool:
    """Whether this is a CI run: ``CI`` set to a true value (``true``, ``1``, ``yes``), as CI services do."""
    value = (os.environ if environ is None else environ).get("CI", "")
    return value.strip().lower() in {"1", "true", "yes", "on"}


def missing_browser_reason(chromium: Path = CHROMIUM) -> str | None:
    """Why the e2e tests cannot run here (no Chromium, no Playwright), or ``None`` when they can."""
    if not chromium.exists():
        return f"no Chromium at {chromium}: install it (apt-get install -y chromium) to run the e2e tests"
    if importlib.util.find_spec("playwright") is None:
        return "playwright (python) is not installed: pip install -r requirements-dev.txt"
    return None


def skip_or_fail(reason: str, *, ci: bool | None = None) -> None:
    """Skip with ``reason`` on a developer machine; fail under CI, where the browser tests must run."""
    if running_in_ci() if ci is None else ci:
        pytest.fail(f"CI=true but the browser tests cannot run: {reason}", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def require_playwright() -> ModuleType:
    """``playwright.sync_api`` for a test module (module level), or skip it / fail under CI when it is missing."""
    if importlib.util.find_spec("playwright") is None:
        skip_or_fail("playwright (python) is not installed: pip install -r requirements-dev.txt")
    return importlib.import_module("playwright.sync_api")
