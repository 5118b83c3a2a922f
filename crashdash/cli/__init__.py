"""Command-line interface: ``crashdash COMMAND ...`` (also ``python -m crashdash``).

Bad input never produces a traceback: a :class:`~crashdash.errors.CrashDataError` is printed as one line on stderr and
the exit code is 2 (argparse usage errors exit 2 too).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

from crashdash import __version__
from crashdash.errors import CrashDataError

# Each module defines register(subparsers); its handlers are set with parser.set_defaults(handler=...).
_COMMAND_MODULES: tuple[str, ...] = ("crashdash.cli.core", "crashdash.cli.models")


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and non-finite floats into JSON-able builtins (NaN/inf → null)."""
    try:
        import numpy as np
    except ImportError:  # pragma: no cover - numpy is a hard dependency
        np = None
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if np is not None and isinstance(value, np.ndarray):
        return [to_jsonable(v) for v in value.tolist()]
    if np is not None and isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def print_json(obj: Any) -> None:
    """Print exactly one JSON object on stdout."""
    sys.stdout.write(json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every registered subcommand."""
    parser = _Parser(prog="crashdash", description="Crash-test workbench: pulse processing, Kelvin/Maxwell models, "
                     "occupant severity.")
    parser.add_argument("--version", action="version", version=f"crashdash {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 success, 2 bad input or usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(handler(args))
    except CrashDataError as exc:
        sys.stderr.write(f"crashdash: error: {exc}\n")
        return 2
    except OSError as exc:
        sys.stderr.write(f"crashdash: error: {exc.strerror or exc}: {getattr(exc, 'filename', '') or ''}\n".rstrip()
                         + "\n")
        return 2
