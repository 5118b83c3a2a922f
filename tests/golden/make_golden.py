"""Write the golden outputs the refactoring must keep: ``python tests/golden/make_golden.py``.

Run once on the code before a behaviour-preserving change; ``tests/test_golden.py`` then holds every later version
to these numbers. Re-running it after an *intended* change of behaviour (a new default, a fixed bug) is a decision to
record in the commit message, never a way to make the test pass.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

from crashdash.cli import main  # noqa: E402
from crashdash.lab.hidden import case_file_text, standard_cases  # noqa: E402

SAMPLE = ROOT / "samples" / "synthetic_kelvin_pole_35kmh.csv"


def run_json(argv: list[str]) -> dict:
    """One CLI command's JSON object (exit code 0 required)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(argv)
    if code != 0:
        raise SystemExit(f"{argv}: exit {code}")
    return json.loads(out.getvalue())


def golden_runs(folder: Path) -> dict[str, list[str]]:
    """Name → CLI argv of every golden run (hidden-case files written into ``folder``)."""
    runs = {"analyze-sample": ["analyze", str(SAMPLE), "--json"]}
    for case in standard_cases():
        path = folder / f"{case.name}.csv"
        path.write_text(case_file_text(case), encoding="utf-8")
        runs[f"diagnose-{case.name}"] = ["diagnose", str(path), "--json"]
    runs["analyze-second_mass"] = ["analyze", str(folder / "second_mass.csv"), "--json"]
    return runs


def main_write() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        golden = {name: run_json(argv) for name, argv in golden_runs(Path(tmp)).items()}
    for run in golden.values():
        run.pop("source", None)  # a file path of the machine that wrote it; the test ignores it
    (HERE / "golden.json").write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main_write()
