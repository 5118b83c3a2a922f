"""``crashdash analyze`` and ``crashdash channels``."""

from __future__ import annotations

import argparse
import sys

from crashdash.cli import add_analysis_arguments, analysis_from_args, print_json, print_result, record_from_args
from crashdash.cli import format_value as _fmt
from crashdash.units import G_MPS2, KMH_PER_MPS


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``analyze`` and ``channels`` subcommands."""
    p = sub.add_parser("analyze", help="process a crash pulse: filter, integrate, metrics, Kelvin/Maxwell, occupant",
                       description="Filter and integrate a crash pulse and report its metrics, the Kelvin model by "
                       "method 1 and by least squares, the Maxwell fit and the occupant severity.")
    add_analysis_arguments(p)
    p.set_defaults(handler=_analyze)

    c = sub.add_parser("channels", help="list the channels of a crash-test file",
                       description="List every channel with its unit, status and description.")
    c.add_argument("file", metavar="FILE", help="crash-test file or NHTSA EV5 file/folder")
    c.add_argument("--time-unit", choices=("s", "ms"), help="time unit when the file does not say")
    c.add_argument("--accel-unit", choices=("g", "m/s2", "ft/s2"), help="acceleration unit when the file does not say")
    c.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    c.set_defaults(handler=_channels)


def _analyze(args: argparse.Namespace) -> int:
    _, result = analysis_from_args(args)
    return print_result(result.to_dict(), as_json=args.json, format_text=format_analysis)


_CONTACT_SOURCES = {"file": "t = 0 of the file", "metadata": "t = 0 of the file, as its metadata say",
                    "channel": "t = 0 marked by the file's time-zero channel",
                    "detected": "detected from the pulse", "manual": "set by hand"}


def _onset_text(d: dict) -> str:
    onset, contact = d.get("onset_time_s"), d.get("contact_time_s")
    if onset is None:
        return "—"
    text = _fmt(onset, ".4f", unit="s")
    if contact is not None and d.get("contact_source") != "detected" and d.get("impact_speed_mps"):
        lag = onset - contact
        text += f" ({lag * 1e3:+.2f} ms after contact ≈ {d['impact_speed_mps'] * lag * 1e3:+.0f} mm of crush)"
    return text


def format_analysis(d: dict) -> str:
    """The human-readable ``analyze`` table from its JSON object."""
    rows: list[tuple[str, str]] = [
        ("source", f"{d['source']} ({d['format']})"),
        ("channel", d["channel"]),
        ("sample rate", _fmt(d["sample_rate_hz"], ".6g", unit="Hz")),
        ("filter", "none" if d["cfc"] is None else f"CFC {d['cfc']} (SAE J211-1)"),
        ("route", d["route"]),
        ("sign", "flipped (file is deceleration-positive)" if d["sign_flipped"] else "SAE (as in file)"),
        ("offset removed", _fmt(d["offset_mps2"], ".3g", 1 / G_MPS2, "g")),
        ("contact instant", f"{_fmt(d['contact_time_s'], '.4f', unit='s')} "
                            f"({_CONTACT_SOURCES.get(str(d.get('contact_source')), '?')})"),
        ("onset of deceleration", _onset_text(d)),
        ("channels averaged", ", ".join(d.get("channels_used") or []) or "—"),
        ("test mass", _fmt(d["mass_kg"], ".5g", unit="kg")),
        ("impact speed v0", f"{_fmt(d['impact_speed_mps'], '.4g', unit='m/s')} "
                            f"({_fmt(d['impact_speed_mps'], '.4g', KMH_PER_MPS, 'km/h')})"),
        ("peak deceleration", f"{_fmt(d['peak_decel_g'], '.4g', unit='g')} at {_fmt(d['peak_time_s'], '.4f', unit='s')}"),
        ("max dynamic crush C", _fmt(d["max_crush_m"], ".4g", unit="m")),
        ("time of max crush t_m", _fmt(d["time_of_max_crush_s"], ".4f", unit="s")),
        ("separation time t_f", _fmt(d["separation_time_s"], ".4f", unit="s")),
        ("rebound speed", _fmt(d["rebound_speed_mps"], ".3g", unit="m/s")),
        ("restitution (COR)", _fmt(d["restitution"], ".3f")),
        ("delta-V", _fmt(d["delta_v_mps"], ".4g", unit="m/s")),
        ("ESW", f"{_fmt(d['esw_mps2'], '.4g', unit='m/s²')} ({_fmt(d['esw_mps2'], '.3g', 1 / G_MPS2, 'g')})"),
        ("centroid time t_c", _fmt(d["centroid_time_s"], ".4f", unit="s")),
        ("t_c / t_m", _fmt(d["tc_over_tm"], ".3f")),
    ]
    spread = d.get("channel_spread")
    if spread:
        rows.append(("channel spread", f"peak {_fmt(spread['peak_decel_g'], '.3g', unit='g')}, "
                                       f"C {_fmt(spread['max_crush_m'], '.3g', 1e3, 'mm')}"))
    if d.get("barrier_peak_force_n") is not None:
        rows.append(("barrier peak force", _fmt(d["barrier_peak_force_n"], ".4g", 1e-3, "kN")))
        rows.append(("energy balance", f"∫F dx to C / ½·m·v0² = {_fmt(d['barrier_energy_ratio'], '.3f')}"))
        rows.append(("impulse balance", f"∫F dt / m·ΔV = {_fmt(d['impulse_ratio'], '.3f')}"))
    if d.get("engine_channel"):
        rows.append(("engine channel", d["engine_channel"]))
    m1 = d.get("kelvin_method1")
    if m1:
        rows.append(("Kelvin method 1", ("feasible" if m1["feasible"] else "INFEASIBLE") +
                     f": ζ = {_fmt(m1['zeta'], '.3f')}, f = {_fmt(m1['f_hz'], '.3f', unit='Hz')}, "
                     f"k = {_fmt(m1['k_n_per_m'], '.5g', unit='N/m')}, c = {_fmt(m1['c_ns_per_m'], '.5g', unit='N·s/m')}"))
        rows.append(("", m1["message"]))
    for key, label in (("kelvin_fit", "Kelvin fit"), ("maxwell_fit", "Maxwell fit")):
        fit = d.get(key)
        if fit:
            rows.append((label, f"k = {_fmt(fit['k_n_per_m'], '.5g', unit='N/m')}, "
                                f"c = {_fmt(fit['c_ns_per_m'], '.5g', unit='N·s/m')}, ζ = {_fmt(fit['zeta'], '.3f')}, "
                                f"f = {_fmt(fit['f_hz'], '.3f', unit='Hz')}, nrmse = {_fmt(fit['nrmse'], '.3f')}, "
                                f"C = {_fmt(fit['max_crush_m'], '.4g', unit='m')}, "
                                f"t_m = {_fmt(fit['time_of_max_crush_s'], '.4f', unit='s')}"))
    occ = d.get("occupant")
    if occ:
        rows.append(("occupant", f"δ = {_fmt(occ['slack_m'], '.3g', unit='m')}, f = {_fmt(occ['restraint_hz'], '.3g', unit='Hz')}: "
                                 f"t* = {_fmt(occ['t_star_s'], '.4f', unit='s')}, v* = {_fmt(occ['v_star_mps'], '.3g', unit='m/s')}, "
                                 f"ridedown {_fmt(occ['ridedown'])}, DAF = {_fmt(occ['daf'], '.3f')}, "
                                 f"a0 = {_fmt(occ['a0_mps2'], '.4g', unit='m/s²')} ({_fmt(occ['a0_g'], '.3g', unit='g')})"))
    width = max(len(k) for k, _ in rows)
    lines = [f"{k:<{width}}  {v}" for k, v in rows]
    for w in d["warnings"]:
        lines.append(f"warning: {w}")
    return "\n".join(lines) + "\n"


def _channels(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from crashdash.channels import barrier_cells, choose_vehicle_channels, engine_channel

    record = record_from_args(args)
    choice = choose_vehicle_channels(record)
    engine = engine_channel(record, record.info(choice.channels[0]).vehicle or "1")
    cells = barrier_cells(record)
    if args.json:
        print_json({
            "source": record.source,
            "format": record.format,
            "default_channel": record.default_channel,
            "mass_kg": record.metadata.mass_kg,
            "impact_speed_mps": record.metadata.impact_speed_mps,
            "title": record.metadata.title,
            "time_zero": record.metadata.time_zero,
            "pulse_channels": list(choice.channels),
            "pulse_reason": choice.reason,
            "barrier_cells": [c.name for c in cells],
            "engine_channel": None if engine is None else engine.name,
            "channels": [asdict(c) for c in record.channels],
            "warnings": list(record.warnings) + list(choice.warnings),
        })
        return 0
    sys.stdout.write(f"{record.source} ({record.format})"
                     + (f": {record.metadata.title}" if record.metadata.title else "") + "\n")
    if record.metadata.mass_kg is not None:
        sys.stdout.write(f"test mass {record.metadata.mass_kg:g} kg\n")
    if record.metadata.impact_speed_mps is not None:
        v = record.metadata.impact_speed_mps
        sys.stdout.write(f"impact speed {v:.4g} m/s ({v * KMH_PER_MPS:.4g} km/h)\n")
    sys.stdout.write("time zero: " + ("first contact, as the file defines it" if record.metadata.time_zero ==
                                      "contact" else "not defined by the file (contact is detected)") + "\n")
    sys.stdout.write(choice.reason + "\n")
    if cells:
        sys.stdout.write(f"barrier: {len(cells)} X load cells ({cells[0].name} …)\n")
    if engine is not None:
        sys.stdout.write(f"engine: channel {engine.name}\n")
    names = [c.name for c in record.channels]
    w = max(len(n) for n in names) if names else 4
    for c in record.channels:
        mark = "*" if c.name in choice.channels else " "
        where = " ".join(x for x in (c.body, c.vehicle and f"veh {c.vehicle}", c.position,
                                     c.part if c.part != "other" else "", c.axis) if x)
        sys.stdout.write(f"{mark} {c.name:<{w}}  {c.unit or '?':<6}  {c.status or '':<3}  {c.description}"
                         + (f"  [{where}]" if where else "") + "\n")
    for warning in list(record.warnings) + list(choice.warnings):
        sys.stdout.write(f"warning: {warning}\n")
    return 0
