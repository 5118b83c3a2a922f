"""Which structure accelerometer a multi-channel test set should offer first (shared by EV5 and ISO-MME)."""

from __future__ import annotations


def location_rank(location: str, *, structure: bool) -> int:
    """Preference of a sensor location for the vehicle pulse, smaller is better.

    Left sill 0, other sill 1, vehicle CG 2, other structure 3, "other" structure location 4, occupant 9.
    Sill accelerometers sit on the stiff rocker structure behind the crush zone; CG mounts on the floor pan or
    tunnel often ring (NHTSA test 7292: the VECG channels ring at about ±100 g and integrate to a ΔV 30-50 %
    short of momentum, while the left sill gives the expected ΔV).

    Parameters
    ----------
    location : sensor location code: NHTSA (``DSLF``, ``LRSL``, ``VECG`` …) or ISO (``SILLLE``, ``VEHC`` …) [-]
    structure : True when the sensor is on the vehicle structure (not on an occupant) [-]
    """
    loc = location.upper()
    if not structure:
        return 9
    is_sill = loc.startswith(("DS", "SILL")) or loc.endswith("SL")
    if is_sill:
        left = (loc.startswith("DS") and "L" in loc[2:]) or (loc.endswith("SL") and loc.startswith("L")) \
            or loc.startswith("SILLLE")
        return 0 if left else 1
    if loc in ("VECG", "VEHC", "VEHCCG"):
        return 2
    return 4 if loc == "OTHR" else 3
