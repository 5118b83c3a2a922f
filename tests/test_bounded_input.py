"""Bounded memory and time on any input (issue 12): size limits on bytes actually read, non-regular files refused
before reading, lying zips, one-line files, the server data folder confined to itself."""

from __future__ import annotations

import io
import os
import socket
import struct
import sys
import time
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

from crashdash.datadir import data_folder, list_data_folder, read_data_entry, resolve_in_data_folder
from crashdash.errors import CrashDataError
from crashdash.readers import read_crash_bytes, read_crash_file
from crashdash.readers._files import expand_zip, read_regular_file
from tests.hostile_files import lying_zip

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "samples" / "synthetic_kelvin_pole_35kmh.csv"


def _csv(rows: int = 400) -> bytes:
    t = np.arange(rows) / 10_000.0
    a = -20.0 * np.sin(np.pi * np.clip(t / 0.03, 0, 1))
    body = "\n".join(f"{ti:.5f},{ai:.4f}" for ti, ai in zip(t, a, strict=True))
    return ("# mass_kg: 1000\n# impact_speed_kmh: 50\ntime_s,accel_x_g\n" + body + "\n").encode()


# ------------------------------------------------------------------------------------------------ size limits


def test_file_over_the_limit_is_refused_by_bytes_read(tmp_path, monkeypatch):
    monkeypatch.setenv("CRASHDASH_MAX_FILE_MB", "0.01")  # 10 KiB
    path = tmp_path / "big.csv"
    path.write_bytes(_csv(2000))
    with pytest.raises(CrashDataError, match=r"big\.csv is .*MB, over the .* limit of one file .*CRASHDASH_MAX_FILE_MB"):
        read_crash_file(path)


def test_limit_holds_when_the_file_system_reports_no_size(monkeypatch):
    if not Path("/proc/self/status").exists():
        pytest.skip("no /proc")
    # /proc files report st_size 0 but have content: the limit is on the bytes read
    data = read_regular_file(Path("/proc/self/status"), label="status", limit=1 << 20)
    assert data.startswith(b"Name:")
    with pytest.raises(CrashDataError, match="grew to more than"):
        read_regular_file(Path("/proc/self/status"), label="status", limit=10)


def test_upload_limits(monkeypatch):
    monkeypatch.setenv("CRASHDASH_MAX_FILE_MB", "0.01")
    with pytest.raises(CrashDataError, match="limit of one file"):
        read_crash_bytes({"a.csv": _csv(2000)})
    monkeypatch.setenv("CRASHDASH_MAX_FILE_MB", "1")
    monkeypatch.setenv("CRASHDASH_MAX_UPLOAD_MB", "0.02")
    files = {f"v01234.{i:03d}": _csv(600) for i in range(1, 5)}  # 4 x ~10 KiB > 20 KiB
    with pytest.raises(CrashDataError, match="over the .* limit of one upload .*CRASHDASH_MAX_UPLOAD_MB"):
        read_crash_bytes(files)


def test_bad_limit_setting_is_named(monkeypatch):
    monkeypatch.setenv("CRASHDASH_MAX_FILE_MB", "lots")
    with pytest.raises(CrashDataError, match="CRASHDASH_MAX_FILE_MB='lots' is not a positive number"):
        read_crash_bytes({"a.csv": _csv()})


def test_zip_within_limits_still_reads():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("run/test.csv", _csv())
    record = read_crash_bytes({"test.zip": buf.getvalue()})
    assert record.default_channel == "accel_x_g"


def test_lying_zip_is_refused_fast_with_bounded_memory():
    # headers say 1 MB, the deflate stream holds 60 MB: refused on the bytes actually unpacked
    data = lying_zip(60_000_000, 1_000_000)
    tracemalloc.start()
    t0 = time.perf_counter()
    with pytest.raises(CrashDataError, match="not a readable zip archive"):
        read_crash_bytes({"lies.zip": data})
    elapsed = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 8_000_000, peak  # ~1 MB member + 1 MiB pieces, not the 60 MB the stream holds
    assert elapsed < 5.0


def test_zip_stops_at_the_upload_limit_on_bytes_unpacked(monkeypatch):
    monkeypatch.setenv("CRASHDASH_MAX_UPLOAD_MB", "2")
    # two honest 1.5 MB members: their sum crosses the limit; declared sizes are honest here, so the early check
    # refuses; with the declared sizes understated the bytes unpacked are counted instead (next assertion)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("a.csv", b"1,2\n" * 400_000)
        zf.writestr("b.csv", b"1,2\n" * 400_000)
    with pytest.raises(CrashDataError, match="limit of one upload"):
        expand_zip(buf.getvalue(), label="two.zip")
    raw = bytearray(buf.getvalue())
    # understate every size field (local headers at offset 22, central directory at offset 24) to 100 bytes
    for sig, off in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        pos = raw.find(sig)
        while pos >= 0:
            raw[pos + off:pos + off + 4] = struct.pack("<I", 100)
            pos = raw.find(sig, pos + 4)
    with pytest.raises(CrashDataError, match="not a readable zip archive|limit"):
        expand_zip(bytes(raw), label="two.zip")


# --------------------------------------------------------------------------------------------- non-regular files


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_devices_are_refused_before_reading(device):
    if not Path(device).exists():
        pytest.skip(f"no {device}")
    t0 = time.perf_counter()
    with pytest.raises(CrashDataError, match="is a character device, not a regular file"):
        read_crash_file(device)
    assert time.perf_counter() - t0 < 2.0


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    with pytest.raises(CrashDataError, match=r"pipe\.csv is a named pipe \(FIFO\)"):
        read_crash_file(fifo)


@pytest.mark.skipif(not hasattr(socket, "AF_UNIX"), reason="no unix sockets")
def test_socket_is_refused(tmp_path):
    path = tmp_path / "s.csv"
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(path))
        with pytest.raises(CrashDataError, match="is a socket"):
            read_crash_file(path)


def test_link_to_a_device_in_a_folder_is_skipped(tmp_path):
    (tmp_path / "zero.csv").symlink_to("/dev/zero")
    (tmp_path / "test.csv").write_bytes(_csv())
    record = read_crash_file(tmp_path)  # the device is not listed: the one text file is read
    assert record.default_channel == "accel_x_g"


# ------------------------------------------------------------------------------------ pathological text files


def test_single_line_of_numbers_is_refused_fast():
    data = ",".join(f"{x:.5f}" for x in np.linspace(-1, 1, 300_000)).encode()  # ~2.7 MB on one line
    t0 = time.perf_counter()
    with pytest.raises(CrashDataError, match="line 1 is .* characters long"):
        read_crash_bytes({"one.csv": data})
    assert time.perf_counter() - t0 < 3.0


def test_too_many_columns_is_refused():
    row = ",".join(["1.0"] * 2500)
    data = "\n".join([row] * 20).encode()
    with pytest.raises(CrashDataError, match="has 2500 fields; a table has at most 2000 columns"):
        read_crash_bytes({"wide.csv": data})


def test_large_csv_costs_little_more_than_its_columns(tmp_path):
    n = 300_000  # ~8 MB of text
    t = np.arange(n) / 20_000.0
    rng = np.random.default_rng(3)
    path = tmp_path / "big.csv"
    with open(path, "w") as fh:
        fh.write("# mass_kg: 1200\n# impact_speed_kmh: 50\ntime_s,ax_g,ay_g\n")
        np.savetxt(fh, np.column_stack([t, rng.normal(size=(n, 2))]), fmt="%.6f", delimiter=",")
        fh.write("END OF DATA\n")
    size = path.stat().st_size
    tracemalloc.start()
    record = read_crash_file(path)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert [c.name for c in record.channels] == ["ax_g", "ay_g"]
    assert record.signal("ax_g").accel_mps2.size == n
    # before: text decoded, split into lines and joined again (~10x the file); now the bytes, the columns and one
    # chunk of the parser (that chunk weighs most on a small file like this one; a 200 MB file costs ~2.7x in all)
    assert peak < 4.0 * size, (peak, size)


def test_footer_and_crlf_still_parse():
    rows = [f"{i * 1e-4:.4f},{np.sin(i / 50):.4f}" for i in range(300)]
    text = "time_s,a_g\r\n" + "\r\n".join(rows) + "\r\nEND OF DATA\r\n# mass_kg: 900\r\n"
    record = read_crash_bytes({"f.csv": text.encode()})
    assert record.metadata.mass_kg == 900
    assert record.signal("a_g").accel_mps2.size == 300


def test_classic_mac_line_ends_parse():
    rows = [f"{i * 1e-4:.4f};{np.sin(i / 50):.4f}".replace(".", ",") for i in range(100)]
    record = read_crash_bytes({"m.csv": ("time_s;a_g\r" + "\r".join(rows) + "\r").encode("cp1252")})
    assert record.signal("a_g").accel_mps2.size == 100


# -------------------------------------------------------------------------------------------- the data folder


@pytest.fixture()
def data_dir(tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    (folder / "test.csv").write_bytes(_csv())
    (folder / "ev5set").mkdir()
    (folder / "ev5set" / "one.csv").write_bytes(_csv())
    outside = tmp_path / "secret"
    outside.mkdir()
    (outside / "passwd.csv").write_bytes(_csv())
    (folder / "etc").symlink_to(outside)
    (folder / "out.csv").symlink_to(outside / "passwd.csv")
    (folder / "zero.csv").symlink_to("/dev/zero")
    (folder / "ev5set" / "escape.csv").symlink_to(outside / "passwd.csv")
    (folder / "inside_link.csv").symlink_to(folder / "test.csv")
    return folder


def test_data_folder_from_environment(data_dir, monkeypatch):
    assert data_folder({"CRASHDASH_DATA_DIR": str(data_dir)}) == data_dir.resolve()
    assert data_folder({"CRASHDASH_DATA_DIR": str(data_dir / "nope")}) is None
    assert data_folder({}) is None


def test_data_folder_lists_only_what_stays_inside(data_dir):
    names = [p.name for p in list_data_folder(data_dir)]
    assert names == ["ev5set", "inside_link.csv", "test.csv"]


@pytest.mark.parametrize("entry", ["etc", "out.csv", "../secret/passwd.csv", "etc/passwd.csv"])
def test_data_folder_refuses_paths_out_of_it(data_dir, entry):
    with pytest.raises(CrashDataError, match="points outside the data folder"):
        resolve_in_data_folder(data_dir, entry)
    with pytest.raises(CrashDataError, match="points outside the data folder"):
        read_data_entry(data_dir, entry)


def test_data_folder_refuses_devices(data_dir):
    with pytest.raises(CrashDataError, match="outside the data folder|character device"):
        read_data_entry(data_dir, "zero.csv")


def test_data_folder_reads_its_files_and_folders(data_dir):
    assert read_data_entry(data_dir, "test.csv").default_channel == "accel_x_g"
    assert read_data_entry(data_dir, "inside_link.csv").default_channel == "accel_x_g"
    # the sub-folder's link out of the folder is not listed, so its one inside file is read
    record = read_data_entry(data_dir, "ev5set")
    assert record.default_channel == "accel_x_g"


def test_messages_name_the_file_not_the_server_path(tmp_path):
    path = tmp_path / "deep" / "folder" / "t.csv"
    path.parent.mkdir(parents=True)
    path.write_bytes(b"time_s,a\n" + b"\n".join(f"{i * 1e-4:.4f},{i % 3}".encode() for i in range(50)))
    with pytest.raises(CrashDataError) as info:
        read_crash_file(path).signal(None)
    assert str(tmp_path) not in str(info.value)
    assert "t.csv" in str(info.value)


def test_sample_still_reads_with_its_source_path():
    record = read_crash_file(SAMPLE)
    assert record.source == str(SAMPLE)
    assert record.metadata.mass_kg == 873


if sys.platform == "win32":  # pragma: no cover
    pytestmark = pytest.mark.skip("POSIX file types")
