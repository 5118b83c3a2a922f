"""Values a lab published with the test: the NHTSA EV5 OCCUPANT line (HIC, its window, chest 3 ms clip, femur loads).

NHTSA's EV5 OCCUPANT section has one pipe-delimited line per occupant. Fields used (1-based, NHTSA Test Reference
Guide, occupant table): 1 vehicle number, 2 occupant location (``01`` driver, ``02`` front passenger, …), 8 dummy
type, 9 dummy size (``50`` 50th male, ``05`` 5th female), 33 HIC, 34 HIC t1 [ms], 35 HIC t2 [ms], 36 chest 3 ms clip
[g], 37 left femur [N], 38 right femur [N]. NHTSA writes 0 for a value it did not measure; those are left out.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from crashdash.record import CrashRecord

SEATS: dict[str, str] = {"01": "driver", "02": "front passenger", "03": "rear left", "04": "rear right",
                         "05": "rear centre"}
"""EV5 occupant location codes (the same spelling as the EV5 reader's positions)."""
SIZES: dict[str, str] = {"50": "50M", "05": "5F"}
"""EV5 dummy size codes → the limit sets of the criteria."""


@dataclass(frozen=True)
class Published:
    """Published values of one occupant (None where the lab gives none).

    Attributes
    ----------
    vehicle, position : where the occupant sat
    size : ``"50M"``, ``"5F"`` or ``""``
    hic, hic_t1_s, hic_t2_s : HIC and its window [s] (NHTSA: the 36 ms HIC for these tests)
    chest_3ms_g : chest 3 ms clip [g]
    femur_left_n, femur_right_n : femur axial forces [N]
    source : where the values come from
    """

    vehicle: str
    position: str
    size: str
    hic: float | None
    hic_t1_s: float | None
    hic_t2_s: float | None
    chest_3ms_g: float | None
    femur_left_n: float | None
    femur_right_n: float | None
    source: str = "NHTSA EV5 OCCUPANT line"

    def to_dict(self) -> dict:
        """JSON-able dict."""
        return {"hic": self.hic, "hic_t1_s": self.hic_t1_s, "hic_t2_s": self.hic_t2_s,
                "chest_3ms_g": self.chest_3ms_g, "femur_left_n": self.femur_left_n,
                "femur_right_n": self.femur_right_n, "dummy_size": self.size, "source": self.source}


def _num(fields: list[str], i: int, scale: float = 1.0) -> float | None:
    try:
        x = float(fields[i - 1])
    except (IndexError, ValueError):
        return None
    return None if x == 0.0 else x * scale


def parse_ev5_occupants(text: str) -> dict[tuple[str, str], Published]:
    """The published values of every occupant in an EV5 file's text, keyed by (vehicle, position).

    Parameters
    ----------
    text : the EV5 file's text [-]
    """
    out: dict[tuple[str, str], Published] = {}
    section = ""
    for line in text.splitlines():
        m = re.fullmatch(r"\s*-{3,}\s*([A-Z ]+?)\s*-{3,}\s*", line)
        if m:
            section = m.group(1)
            continue
        if section != "OCCUPANT" or not line.strip():
            continue
        f = [x.strip() for x in line.split("|")]
        if len(f) < 38:
            continue
        vehicle, position = f[0], SEATS.get(f[1], f[1])
        out[(vehicle, position)] = Published(
            vehicle=vehicle, position=position, size=SIZES.get(f[8], ""), hic=_num(f, 33),
            hic_t1_s=_num(f, 34, 1e-3), hic_t2_s=_num(f, 35, 1e-3), chest_3ms_g=_num(f, 36),
            femur_left_n=_num(f, 37), femur_right_n=_num(f, 38))
    return out


def published_for_record(record: CrashRecord) -> dict[tuple[str, str], Published]:
    """Published occupant values of an EV5 record read from disk ({} for other formats or uploads).

    The EV5 reader does not carry the OCCUPANT line, so its text is read again from ``record.source`` when that is
    an EV5 file on disk.
    """
    if record.format != "nhtsa-ev5":
        return {}
    path = Path(record.source)
    if not (path.suffix.lower() == ".ev5" and path.is_file()):
        return {}
    try:
        return parse_ev5_occupants(path.read_text(encoding="latin-1"))
    except OSError:
        return {}


def published_from_files(files: dict[str, bytes]) -> dict[tuple[str, str], Published]:
    """Published occupant values from an uploaded file set: the first ``*.EV5`` file among ``files`` ({} if none).

    Parameters
    ----------
    files : file name → bytes, as uploaded [-]
    """
    for name, data in files.items():
        if name.lower().endswith(".ev5"):
            return parse_ev5_occupants(bytes(data).decode("latin-1"))
    return {}
