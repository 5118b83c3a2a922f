"""Code shape of ``crashdash/``: a function longer than 80 lines says why in its docstring (issue 11).

The length is counted from the ``def`` line to the function's last line, docstring included. The reason is a
paragraph of the docstring that starts with ``Length:``.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "crashdash"
MAX_LINES = 80


def long_functions_without_reason(root: Path = PACKAGE, max_lines: int = MAX_LINES) -> list[str]:
    """``path:line name (N lines)`` of each function under ``root`` longer than ``max_lines`` with no ``Length:``
    paragraph in its docstring."""
    out = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            assert node.end_lineno is not None
            n = node.end_lineno - node.lineno + 1
            doc = ast.get_docstring(node) or ""
            if n > max_lines and not any(p.lstrip().startswith("Length:") for p in doc.split("\n\n")):
                out.append(f"{path.relative_to(root.parent)}:{node.lineno} {node.name} ({n} lines)")
    return out


def test_the_scan_finds_a_long_function_and_accepts_its_reason(tmp_path: Path) -> None:
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES))
    (tmp_path / "long.py").write_text(f'def f():\n    """Too long."""\n{body}\n')
    (tmp_path / "said.py").write_text(f'def g():\n    """Long.\n\n    Length: a table.\n    """\n{body}\n')
    (tmp_path / "short.py").write_text('def h():\n    """Short."""\n    return 1\n')
    assert long_functions_without_reason(tmp_path) == [f"{tmp_path.name}/long.py:1 f ({MAX_LINES + 2} lines)"]


def test_no_function_over_80_lines_without_a_reason_in_its_docstring() -> None:
    missing = long_functions_without_reason()
    assert not missing, ("functions over 80 lines with no 'Length:' paragraph in their docstring (split them, or "
                         "say why they are long): " + "; ".join(missing))
