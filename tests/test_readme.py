"""The README's promises hold: its Python example runs, and `.ci/run` runs its Quick start test command verbatim."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text(encoding="utf-8")


def test_the_python_example_runs() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks, "README has no Python example"
    proc = subprocess.run([sys.executable, "-c", blocks[0]], cwd=REPO, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(REPO)})
    assert proc.returncode == 0, proc.stderr
    crush_m, tm_s, cor = (float(v) for v in proc.stdout.splitlines()[0].split())
    # The bundled sample is a synthetic Kelvin pole impact (README): v0 = 35 km/h, ζ = 0.2, f = 5 Hz. Written out from
    # Pawlus et al. section 2 (eq. 27 text, C = x(t_m)): ω t_m = arctan(√(1−ζ²)/ζ)/√(1−ζ²) = 1.3977 → t_m = 44.49 ms; C = (v0/ω)·e^(−ζωt_m) = 0.2340 m;
    # COR = exp(−ζ/√(1−ζ²)·arccos(2ζ²−1)) = 0.5718. The measured pulse carries noise and ringing: 2 % on each.
    assert abs(crush_m / 0.2340 - 1) < 0.02
    assert abs(tm_s / 0.04449 - 1) < 0.02
    assert abs(cor / 0.5718 - 1) < 0.02


def test_ci_runs_the_quick_start_test_command_verbatim() -> None:
    commands = re.findall(r"```bash\n(.*?)\n```", README.split("## Quick start", 1)[1].split("\n## ", 1)[0], flags=re.S)
    assert len(commands) == 2, "the Quick start has exactly two commands"
    assert "streamlit run app.py" in commands[0]
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert commands[1] in ci
