"""Values a lab published with the test (NHTSA EV5: the OCCUPANT line: HIC, its window, chest 3 ms clip, femur loads).

The EV5 reader (:mod:`crashdash.readers.ev5`) owns the parsing of the OCCUPANT section and puts the values on the
record (``record.metadata.published``, :class:`~crashdash.record.PublishedOccupant`), so a set read from a folder
and one uploaded as bytes carry the same values. This module only looks them up by (vehicle, position).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from crashdash.record import CrashRecord, PublishedOccupant

Published = PublishedOccupant
"""The published values of one occupant (the record's type, under the name the severity report uses)."""


def _by_seat(occupants: Iterable[PublishedOccupant]) -> dict[tuple[str, str], PublishedOccupant]:
    return {(p.vehicle, p.position): p for p in occupants}


def parse_ev5_occupants(text: str) -> dict[tuple[str, str], PublishedOccupant]:
    """The published values of every occupant in an EV5 file's text, keyed by (vehicle, position).

    Parameters
    ----------
    text : the EV5 file's text [-]
    """
    from crashdash.readers.ev5 import published_from_ev5_text

    return _by_seat(published_from_ev5_text(text))


def published_for_record(record: CrashRecord) -> dict[tuple[str, str], PublishedOccupant]:
    """Published occupant values the record carries, keyed by (vehicle, position) ({} when the file gives none).

    Parameters
    ----------
    record : the test as read (from a path or from bytes) [-]
    """
    return _by_seat(record.metadata.published)


def published_from_files(files: Mapping[str, bytes]) -> dict[tuple[str, str], PublishedOccupant]:
    """Published occupant values from an uploaded file set: the first ``*.EV5`` file among ``files`` ({} if none).

    Parameters
    ----------
    files : file name → bytes, as uploaded [-]
    """
    for name, data in files.items():
        if name.lower().endswith(".ev5"):
            return parse_ev5_occupants(bytes(data).decode("latin-1"))
    return {}
