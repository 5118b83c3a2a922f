"""The library's type hints are checked, not just written: mypy must find no error in ``crashdash/``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_mypy_finds_no_error_in_the_core() -> None:
    proc = subprocess.run([sys.executable, "-m", "mypy", "crashdash", "--ignore-missing-imports", "--no-incremental"],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
