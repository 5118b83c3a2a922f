"""``crashdash kelvin`` (method 1 calculator) and ``crashdash occupant`` (ESW / DAF occupant severity)."""

from __future__ import annotations

import argparse
import math

from crashdash.cli import print_json
from crashdash.errors import CrashDataError
from crashdash.limits import check_mass_kg, check_v0_mps
from crashdash.models.kelvin import kelvin_method1
from crashdash.models.occupant import occupant_severity


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``kelvin`` and ``occupant`` subcommands."""
    p = subparsers.add_parser("kelvin", help="Kelvin spring/damper from v0, t_m, C and mass (the paper's method 1)",
                              description="Kelvin model parameters from the impact speed, time of maximum crush, "
                              "maximum crush and mass (Pawlus et al. method 1), with a feasibility check.")
    p.add_argument("--v0", type=_number, required=True, metavar="M_S", help="impact speed [m/s]")
    p.add_argument("--tm", type=_number, required=True, metavar="S", help="time of maximum dynamic crush t_m [s]")
    p.add_argument("--crush", type=_number, required=True, metavar="M", help="maximum dynamic crush C [m]")
    p.add_argument("--mass", type=_number, required=True, metavar="KG", help="vehicle mass [kg]")
    p.add_argument("--zeta", type=_number, metavar="Z", help="use this damping ratio (a chart reading) instead of solving")
    p.add_argument("--f", type=_number, metavar="HZ", dest="f_hz",
                   help="use this natural frequency (e.g. the paper's rounded 2.2 Hz) instead of f = τ_m/(2π t_m)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.set_defaults(handler=_kelvin)

    q = subparsers.add_parser("occupant", help="occupant peak deceleration from ESW, ridedown and DAF",
                              description="Occupant severity (Pawlus et al. section 4): ESW, t*, v*, DAF, a0.")
    q.add_argument("--v0", type=_number, required=True, metavar="M_S", help="impact speed [m/s]")
    q.add_argument("--crush", type=_number, required=True, metavar="M", help="maximum dynamic crush C [m]")
    q.add_argument("--tm", type=_number, required=True, metavar="S", help="time of maximum dynamic crush t_m [s]")
    q.add_argument("--slack", type=_number, required=True, metavar="M", help="restraint slack δ [m]")
    q.add_argument("--restraint-hz", type=_number, required=True, metavar="HZ", help="restraint natural frequency [Hz]")
    q.add_argument("--t-star", choices=("ridedown", "square_wave"), default="ridedown",
                   help="t* formula: ridedown √(δ/C)·t_m (paper 6.4, default) or square_wave √(2δ/ESW) (eq. 23)")
    q.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    q.set_defaults(handler=_occupant)


def _check(flags: dict[str, float | None], *, allow_zero: tuple[str, ...] = ()) -> None:
    """One-line CrashDataError naming the flag, before the model functions see the values."""
    for flag, value in flags.items():
        if value is None:
            continue
        ok = math.isfinite(value) and (value >= 0 if flag in allow_zero else value > 0)
        if not ok:
            bound = ">= 0" if flag in allow_zero else "> 0"
            raise CrashDataError(f"{flag} must be a finite number {bound}, got {value:g}.")


def _table(rows: list[tuple[str, str]]) -> str:
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def _kelvin(args: argparse.Namespace) -> int:
    _check({"--v0": args.v0, "--tm": args.tm, "--crush": args.crush, "--mass": args.mass, "--zeta": args.zeta,
            "--f": args.f_hz}, allow_zero=("--zeta",))
    check_v0_mps(args.v0, what="--v0")
    check_mass_kg(args.mass, what="--mass")
    r = kelvin_method1(v0_mps=args.v0, tm_s=args.tm, crush_m=args.crush, mass_kg=args.mass, zeta=args.zeta,
                       f_hz=args.f_hz)
    if args.json:
        print_json(r.to_dict())
        return 0
    rows = [
        ("t_c/t_m", f"{r.ratio:.4f}"),
        ("feasible", "yes" if r.feasible else "no"),
        ("zeta", f"{r.zeta:.4g} ({r.zeta_source.replace('_', ' ')}, {r.regime})"),
        ("f", f"{r.f_hz:.4f} Hz"),
        ("k", f"{r.k_n_per_m:,.0f} N/m"),
        ("c", f"{r.c_ns_per_m:,.1f} N·s/m"),
        ("model t_m", f"{r.model_tm_s:.4f} s"),
        ("model C", f"{r.model_crush_m:.4f} m ({r.crush_error * 100:+.1f} %)"),
    ]
    print(_table(rows))
    print(r.message)
    return 0


def _occupant(args: argparse.Namespace) -> int:
    _check({"--v0": args.v0, "--crush": args.crush, "--tm": args.tm, "--slack": args.slack,
            "--restraint-hz": args.restraint_hz})
    check_v0_mps(args.v0, what="--v0")
    r = occupant_severity(v0_mps=args.v0, crush_m=args.crush, tm_s=args.tm, slack_m=args.slack,
                          restraint_hz=args.restraint_hz, method=args.t_star)
    if args.json:
        print_json(r.to_dict())
        return 0
    rows = [
        ("ESW", f"{r.esw_mps2:.2f} m/s²"),
        ("t*", f"{r.t_star_s:.4f} s  [{r.t_star_formula}]"),
        ("v*", f"{r.v_star_mps:.3f} m/s"),
        ("ridedown", "yes (slack < crush)" if r.ridedown else "no (slack >= crush)"),
        ("DAF", f"{r.daf:.3f}"),
        ("a0", f"{r.a0_mps2:.1f} m/s² = {r.a0_g:.1f} g"),
    ]
    print(_table(rows))
    return 0
