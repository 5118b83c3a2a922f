"""Synthetic multi-channel test sets, written as an NHTSA EV5 set or an ISO-MME folder, from a known truth.

A rigid vehicle of mass m hits a rigid load-cell barrier at v0 at t = 0 (the file's time zero, first contact). Its
rear body does not decelerate for ``onset_s`` (the bumper and crash boxes crush at v0 first), then follows a
half-sine pulse a(τ) = −A·sin(πτ/T), τ = t − onset, 0 ≤ τ ≤ T, with A set by the restitution e:
ΔV = 2AT/π = (1 + e)·v0. Closed forms (v(τ) = v0 − (AT/π)(1 − cos(πτ/T))):

* t_m = onset + (T/π)·acos((e − 1)/(e + 1));
* C = v0·onset + v0·τ_m − (AT/π)(τ_m − (T/π)·sin(πτ_m/T)), τ_m = t_m − onset;
* barrier force F(t) = −m·a(t), so ∫F dx to t_m = ½·m·v0² and ∫F dt to separation = m·ΔV exactly.

Channels (vehicle 1): left/right rear-seat crossmember X = a·(1 ± ε) (their mean is a; a known left/right
difference), left/right sill X = a·(1 ± 2ε) shifted 1 ms earlier (a stiffer load path), vehicle CG X with a
decaying 180 Hz ring, an engine X channel (the body pulse plus an engine strike), the driver's head and chest X,
and the barrier's X load cells whose sum is F (a few cells dead). Every channel gets seeded noise and an offset.
The files are always labelled synthetic in their title.
"""

from __future__ import annotations

import io
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from crashdash.errors import CrashDataError, require_positive
from crashdash.units import G_MPS2, KMH_PER_MPS


@dataclass(frozen=True)
class SetTruth:
    """The truth of a synthetic set (file time base: contact at t = 0).

    Attributes
    ----------
    mass_kg, v0_mps : test mass [kg] and impact speed [m/s]
    onset_s : when the rear body starts to decelerate [s]
    duration_s : half-sine length T [s]
    restitution : e [-]
    epsilon : left/right rear-seat difference a·(1 ± ε) [-]
    time_of_max_crush_s : t_m [s]
    max_crush_m : C [m]
    separation_time_s : onset + T [s]
    delta_v_mps : (1 + e)·v0 [m/s]
    peak_decel_g : A / g (of the body, unfiltered) [g]
    barrier_peak_force_n : m·A [N]
    n_cells, n_dead_cells : barrier load cells written, of them constant zero
    """

    mass_kg: float
    v0_mps: float
    onset_s: float
    duration_s: float
    restitution: float
    epsilon: float
    time_of_max_crush_s: float
    max_crush_m: float
    separation_time_s: float
    delta_v_mps: float
    peak_decel_g: float
    barrier_peak_force_n: float
    n_cells: int
    n_dead_cells: int


def _half_sine_stop(v0: float, onset: float, duration: float, amp: float) -> tuple[float, float]:
    """(t_m, C) of v0 − (AT/π)(1 − cos(πτ/T)) after ``onset`` (module notes); NaN when it never stops."""
    arg = 1.0 - math.pi * v0 / (amp * duration)
    if arg < -1.0:
        return math.nan, math.nan
    tau_m = duration / math.pi * math.acos(arg)
    crush = v0 * onset + v0 * tau_m - amp * duration / math.pi * (
        tau_m - duration / math.pi * math.sin(math.pi * tau_m / duration))
    return onset + tau_m, crush


def scaled_stop(truth: SetTruth, scale: float) -> tuple[float, float]:
    """(t_m [s], C [m]) of the body pulse multiplied by ``scale`` (a left or right sensor a·(1 ± ε)); NaN when
    that pulse does not stop the vehicle.

    Parameters
    ----------
    truth : the set's truth [-]
    scale : factor on the pulse [-], > 0
    """
    require_positive(scale=scale)
    return _half_sine_stop(truth.v0_mps, truth.onset_s, truth.duration_s, scale * truth.peak_decel_g * G_MPS2)


def set_truth(*, mass_kg: float = 1500.0, v0_mps: float = 56.0 / KMH_PER_MPS, onset_s: float = 0.004,
              duration_s: float = 0.090, restitution: float = 0.2, epsilon: float = 0.05, n_cells: int = 16,
              n_dead_cells: int = 2) -> SetTruth:
    """The closed-form truth of a synthetic set (see the module notes).

    Parameters
    ----------
    mass_kg : test mass [kg], > 0
    v0_mps : impact speed [m/s], > 0
    onset_s : delay of the rear-body deceleration after contact [s], ≥ 0
    duration_s : half-sine length T [s], > 0
    restitution : e [-], 0 ≤ e < 1
    epsilon : left/right rear-seat difference [-], 0 ≤ ε < 0.5
    n_cells : barrier load cells [-], ≥ 1 (0: no barrier)
    n_dead_cells : of them constant zero [-], < n_cells
    """
    require_positive(mass_kg=mass_kg, v0_mps=v0_mps, duration_s=duration_s)
    if not (0 <= onset_s < duration_s and 0 <= restitution < 1 and 0 <= epsilon < 0.5
            and 0 <= n_dead_cells <= max(0, n_cells - 1)):
        raise CrashDataError("set_truth needs 0 ≤ onset < T, 0 ≤ e < 1, 0 ≤ ε < 0.5 and fewer dead cells than "
                             "cells.")
    amp = (1 + restitution) * v0_mps * math.pi / (2 * duration_s)
    t_m, crush = _half_sine_stop(v0_mps, onset_s, duration_s, amp)
    return SetTruth(mass_kg=mass_kg, v0_mps=v0_mps, onset_s=onset_s, duration_s=duration_s,
                    restitution=restitution, epsilon=epsilon, time_of_max_crush_s=t_m,
                    max_crush_m=crush, separation_time_s=onset_s + duration_s,
                    delta_v_mps=(1 + restitution) * v0_mps, peak_decel_g=amp / G_MPS2,
                    barrier_peak_force_n=mass_kg * amp, n_cells=n_cells, n_dead_cells=n_dead_cells)


def body_accel(truth: SetTruth, t_s: NDArray[np.float64], *, shift_s: float = 0.0) -> NDArray[np.float64]:
    """The rear body's acceleration a(t) [m/s²], SAE sign (the half-sine after the onset, optionally shifted).

    Parameters
    ----------
    truth : the set's truth [-]
    t_s : times, file time base [s]
    shift_s : move the pulse this much later [s]
    """
    amp = truth.peak_decel_g * G_MPS2
    tau = np.asarray(t_s, dtype=np.float64) - truth.onset_s - shift_s
    inside = (tau >= 0) & (tau <= truth.duration_s)
    return np.where(inside, -amp * np.sin(np.pi * np.clip(tau, 0, truth.duration_s) / truth.duration_s), 0.0)


@dataclass(frozen=True)
class _Channel:
    vehicle: str
    sensor: str
    seat: str
    location: str
    axis: str
    unit: str
    comment: str
    iso_code: str
    values: NDArray[np.float64]  # in the unit


def _channels(truth: SetTruth, t: NDArray[np.float64], seed: int) -> list[_Channel]:
    rng = np.random.default_rng(seed)
    a = body_accel(truth, t)
    eps = truth.epsilon

    def noisy_g(accel: NDArray[np.float64], offset_g: float, sigma_g: float = 0.15) -> NDArray[np.float64]:
        return accel / G_MPS2 + offset_g + rng.normal(0.0, sigma_g, t.size)

    ring = np.where(t > truth.onset_s, -8.0 * G_MPS2 * np.exp(-(t - truth.onset_s) / 0.03)
                    * np.sin(2 * np.pi * 180.0 * (t - truth.onset_s)), 0.0)
    strike = np.where((t > 0.020) & (t < 0.035), -35.0 * G_MPS2 * np.sin(np.pi * (t - 0.020) / 0.015), 0.0)
    out = [
        _Channel("1", "AC", "NA", "OTHR", "XG", "G'S", "LEFT REAR SEAT CROSSMEMBER", "10SECMLE0000ACXP",
                 noisy_g(a * (1 + eps), 0.30)),
        _Channel("1", "AC", "NA", "OTHR", "XG", "G'S", "RIGHT REAR SEAT CROSSMEMBER", "10SECMRI0000ACXP",
                 noisy_g(a * (1 - eps), -0.20)),
        _Channel("1", "AC", "NA", "DSLF", "XG", "G'S", "NO COMMENTS", "10SILLLE0000ACXP",
                 noisy_g(body_accel(truth, t, shift_s=-0.001) * (1 + 2 * eps), 0.10)),
        _Channel("1", "AC", "NA", "DSRF", "XG", "G'S", "NO COMMENTS", "10SILLRI0000ACXP",
                 noisy_g(body_accel(truth, t, shift_s=-0.001) * (1 - 2 * eps), -0.10)),
        _Channel("1", "AC", "NA", "VECG", "XG", "G'S", "NO COMMENTS", "10VEHCCG0000ACXP", noisy_g(a + ring, 0.05)),
        _Channel("1", "AC", "NA", "ENGN", "XG", "G'S", "NO COMMENTS", "10ENGN000000ACXP",
                 noisy_g(a + strike, 0.15, 0.3)),
        _Channel("1", "AC", "01", "HDCG", "XL", "G'S", "NO COMMENTS", "11HEAD0000H3ACXP",
                 noisy_g(body_accel(truth, t, shift_s=0.045) * 1.8, 0.0, 0.3)),
        _Channel("1", "AC", "01", "CHST", "XL", "G'S", "NO COMMENTS", "11CHST0000H3ACXP",
                 noisy_g(body_accel(truth, t, shift_s=0.035) * 1.3, 0.0, 0.3)),
    ]
    if truth.n_cells:
        force = -truth.mass_kg * a
        live = truth.n_cells - truth.n_dead_cells
        weights = rng.dirichlet(np.full(live, 3.0))
        side = int(math.ceil(math.sqrt(truth.n_cells)))
        for i in range(truth.n_cells):
            row, col = divmod(i, side)
            share = np.zeros_like(t) if i >= live else (
                weights[i] * force + rng.uniform(-400, 400) + rng.normal(0.0, 150.0, t.size))
            out.append(_Channel("0", "LC", "NA", "OTHR", "XG", "NWT", f"BARRIER LOAD CELL ROW {row + 1} COLUMN "
                                f"{col + 1}", f"B0FBAR{row + 1:02d}{col + 1:02d}00FOXP", share))
    return out


def _grid(fs_hz: float, pre_s: float, post_s: float) -> NDArray[np.float64]:
    n_pre, n_post = int(round(pre_s * fs_hz)), int(round(post_s * fs_hz))
    return np.arange(-n_pre, n_post + 1) / fs_hz


def _sampled(truth: SetTruth | None, *, fs_hz: float, pre_s: float, post_s: float,
             seed: int) -> tuple[SetTruth, NDArray[np.float64], list[_Channel]]:
    """The truth (default :func:`set_truth`), the sample grid and the channels a set writes, inputs checked."""
    truth = truth or set_truth()
    require_positive(fs_hz=fs_hz, pre_s=pre_s, post_s=post_s)
    t = _grid(fs_hz, pre_s, post_s)
    return truth, t, _channels(truth, t, seed)


def ev5_set(truth: SetTruth | None = None, *, stem: str = "v90001", fs_hz: float = 10_000.0, pre_s: float = 0.05,
            post_s: float = 0.25, seed: int = 9) -> dict[str, bytes]:
    """The files of a synthetic NHTSA EV5 set: ``<stem>.EV5`` and ``<stem>.NNN``, name → content.

    Parameters
    ----------
    truth : the truth (default :func:`set_truth`) [-]
    stem : file stem, ``vNNNNN`` [-]
    fs_hz : sample rate [Hz], > 0
    pre_s, post_s : record span before and after contact [s], > 0
    seed : noise seed [-]
    """
    truth, t, channels = _sampled(truth, fs_hz=fs_hz, pre_s=pre_s, post_s=post_s, seed=seed)
    kmh = truth.v0_mps * KMH_PER_MPS
    delt_us = 1e6 / fs_hz
    nfp, nlp = int(round(t[0] * fs_hz)), int(round(t[-1] * fs_hz))
    test = ["V5", "SYNTHETIC RIGID BARRIER TEST (crashdash synth_sets, not a real test)", "SYNTHETIC",
            "01/JAN/2026", "SYN", "", "", "", "BAR", "", "", "", "", "", f"{kmh:.2f}", "", "", "", str(len(channels))]
    vehicle = ["1"] + [""] * 9 + [f"{truth.mass_kg:g}"] + ["0"] * 30 + [f"{kmh:.2f}"]
    lines = ["# Source: crashdash synthetic set (crashdash.synth_sets), not NHTSA data", "----- EV5 -----",
             "----- TEST -----", "|".join(test) + "|", "----- VEHICLE -----", "|".join(vehicle) + "|",
             "----- INSTRUMENTATION -----"]
    files: dict[str, bytes] = {}
    for number, ch in enumerate(channels, start=1):
        lines.append("|".join([ch.vehicle, str(number), ch.sensor, ch.seat, ch.location, ch.axis, "SEC", ch.unit,
                               "1650", "SYNTHETIC", "01/JAN/2026", "2000", "0", "0.0", str(nfp), str(nlp),
                               f"{delt_us:g}", "AM", "P", ch.comment]))
        text = "\n".join(f"{x:.6f}\t{y:.6f}" for x, y in zip(t, ch.values)) + "\n"
        files[f"{stem}.{number:03d}"] = text.encode()
    files[f"{stem}.EV5"] = ("\n".join(lines) + "\n").encode()
    return files


def isomme_set(truth: SetTruth | None = None, *, stem: str = "synth9", fs_hz: float = 10_000.0,
               pre_s: float = 0.05, post_s: float = 0.25, seed: int = 9) -> dict[str, bytes]:
    """The files of a synthetic ISO-MME folder: ``<stem>.mme``, ``Channel/<stem>.chn``, ``Channel/<stem>.NNN``.

    Parameters
    ----------
    truth, fs_hz, pre_s, post_s, seed : as for :func:`ev5_set` [-, Hz, s, s, -]
    stem : test name [-]
    """
    truth, t, channels = _sampled(truth, fs_hz=fs_hz, pre_s=pre_s, post_s=post_s, seed=seed)
    files: dict[str, bytes] = {}
    files[f"{stem}.mme"] = (
        "Data format edition number :1.6\n"
        "Title :SYNTHETIC RIGID BARRIER TEST (crashdash synth_sets, not a real test)\n"
        "Number of test objects :1\n"
        "Name of test object 1 :synthetic vehicle\n"
        f"Velocity test object 1 :{truth.v0_mps:.6f}\n"
        f"Mass test object 1 :{truth.mass_kg:g}\n"
        "Driver position object 1 :1\n").encode()
    chn = [f"Number of channels :{len(channels)}"]
    for number, ch in enumerate(channels, start=1):
        unit = "g" if ch.unit == "G'S" else "N"
        name = f"{ch.iso_code} {ch.comment.lower()}"
        chn.append(f"Name of channel {number:03d} :{ch.iso_code} / {name}")
        head = [f"Name of the channel :{name}", f"Channel code :{ch.iso_code}", f"Unit :{unit}",
                f"Time of first sample :{t[0]:.6f}", f"Sampling interval :{1 / fs_hz:.9g}",
                f"Number of samples :{t.size}"]
        body = "\n".join(f"{y:.6f}" for y in ch.values)
        files[f"Channel/{stem}.{number:03d}"] = ("\n".join(head) + "\n" + body + "\n").encode()
    files[f"Channel/{stem}.chn"] = ("\n".join(chn) + "\n").encode()
    return files


def write_set(files: dict[str, bytes], folder: str | Path) -> Path:
    """Write a set's files into a folder (created); returns the folder.

    Parameters
    ----------
    files : name → content, from :func:`ev5_set` or :func:`isomme_set` [-]
    folder : where to write [-]
    """
    root = Path(folder)
    for name, data in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    return root


def zip_set(files: dict[str, bytes]) -> bytes:
    """A set's files as one zip archive (for an upload).

    Parameters
    ----------
    files : name → content [-]
    """
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buffer.getvalue()
