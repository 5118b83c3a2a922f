"""The one reader registry: each reader module registers a sniff function and a read function here."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from crashdash.readers._files import FileSet
from crashdash.record import CrashRecord

SniffFunction = Callable[[FileSet], bool]
ReadFunction = Callable[..., CrashRecord]


@dataclass(frozen=True)
class ReaderSpec:
    """A registered reader.

    Attributes
    ----------
    name : format name, also :attr:`CrashRecord.format` (e.g. ``"nhtsa-ev5"``)
    description : one human line naming the format and its file endings
    sniff : True when the reader recognises the file set
    read : ``read(files, *, time_unit, accel_unit) -> CrashRecord``
    """

    name: str
    description: str
    sniff: SniffFunction
    read: ReadFunction
    priority: int = 50


READERS: list[ReaderSpec] = []
"""Registered readers in sniffing order (specific formats first, delimited text last)."""


def register_reader(name: str, description: str, sniff: SniffFunction, *,
                    priority: int = 50) -> Callable[[ReadFunction], ReadFunction]:
    """Decorator that registers a read function under a format name.

    Parameters
    ----------
    name : format name [-]
    description : one human line describing the format [-]
    sniff : recognises a :class:`FileSet` the reader can read [-]
    priority : sniffing order, smaller first; catch-all formats use a large number [-]
    """

    def decorate(read: ReadFunction) -> ReadFunction:
        if any(r.name == name for r in READERS):
            raise ValueError(f"reader {name!r} registered twice")
        READERS.append(ReaderSpec(name, description, sniff, read, priority))
        READERS.sort(key=lambda r: r.priority)
        return read

    return decorate


def supported_formats_text() -> str:
    """The registered formats as one human phrase, for error messages."""
    return "; ".join(r.description for r in READERS)
