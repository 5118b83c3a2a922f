"""Behaviour is kept through refactoring: today's CLI outputs against the golden ones in ``tests/golden/golden.json``.

The golden file was written by ``tests/golden/make_golden.py`` on the code before the architecture step (issue 11).
Every number and message it holds must come out the same (floats to 1e-9 relative); keys and list entries added
since are allowed (a new JSON key, a new candidate effect in a diagnosis). Lists of candidates are matched by their
``effect``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from golden.make_golden import golden_runs, run_json

GOLDEN: dict[str, Any] = json.loads((Path(__file__).parent / "golden" / "golden.json").read_text(encoding="utf-8"))
IGNORED_KEYS = {"source"}  # a file path, different on every run


def assert_kept(old: Any, new: Any, where: str) -> None:
    """Every value of ``old`` is in ``new`` at the same place (dict keys and candidate lists may have grown)."""
    if isinstance(old, dict):
        assert isinstance(new, dict), f"{where}: was an object"
        for key, value in old.items():
            if key in IGNORED_KEYS:
                continue
            assert key in new, f"{where}.{key}: missing"
            assert_kept(value, new[key], f"{where}.{key}")
    elif isinstance(old, list) and old and all(isinstance(o, dict) and "effect" in o for o in old):
        by_effect = {n.get("effect"): n for n in new if isinstance(n, dict)}
        for o in old:
            assert o["effect"] in by_effect, f"{where}: candidate {o['effect']} missing"
            assert_kept(o, by_effect[o["effect"]], f"{where}[{o['effect']}]")
    elif isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), f"{where}: list length {len(old)} → {new!r:.80}"
        for i, (o, n) in enumerate(zip(old, new)):
            assert_kept(o, n, f"{where}[{i}]")
    elif isinstance(old, float) and isinstance(new, (int, float)) and not isinstance(new, bool):
        assert math.isclose(old, new, rel_tol=1e-9, abs_tol=1e-12), f"{where}: {old!r} → {new!r}"
    else:
        assert old == new, f"{where}: {old!r} → {new!r}"


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, list[str]]:
    return golden_runs(tmp_path_factory.mktemp("golden"))


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_output_is_kept(name, runs):
    assert_kept(GOLDEN[name], run_json(runs[name]), name)


def test_assert_kept_catches_a_changed_number():
    with pytest.raises(AssertionError, match="nrmse"):
        assert_kept({"a": {"nrmse": 0.01}}, {"a": {"nrmse": 0.0100001}}, "x")
    assert_kept({"a": [{"effect": "e", "v": 1.0}]}, {"a": [{"effect": "f"}, {"effect": "e", "v": 1.0}], "b": 2}, "x")
