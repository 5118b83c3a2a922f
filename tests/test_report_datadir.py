"""The Report page hashes a server data-folder test through crashdash.datadir: confined to the folder.

Before, the page re-read the test's path with batch.read_test_files, which follows every symbolic link: a test folder
holding a link out of the data folder (to a file or to a folder) had the outside files read and hashed into the
report, while the reader itself leaves them out of the test.
"""

from __future__ import annotations

import hashlib
import os
import time
from pathlib import Path

import pytest

from crashdash.datadir import data_entry_files
from crashdash.errors import CrashDataError
from crashdash.synth import kelvin_test_file

pytest.importorskip("streamlit")
from streamlit.testing.v1 import AppTest  # noqa: E402

APP = Path(__file__).resolve().parents[1] / "app.py"
GOOD = kelvin_test_file(zeta=0.1, f_hz=6.0, seed=41).encode()
SECRET = b"time_s,a_g\n0,0\n0.001,1\n# not for the report\n"


@pytest.fixture()
def folder(tmp_path: Path, monkeypatch) -> Path:
    data = tmp_path / "data"
    data.mkdir()
    outside = tmp_path / "secret"
    outside.mkdir()
    (outside / "passwd.csv").write_bytes(SECRET)
    (data / "pole.csv").write_bytes(GOOD)
    (data / "out.csv").symlink_to(outside / "passwd.csv")
    (data / "zeros.csv").symlink_to("/dev/zero")
    test_set = data / "setA"
    test_set.mkdir()
    (test_set / "test.csv").write_bytes(GOOD)
    (test_set / "escape.csv").symlink_to(outside / "passwd.csv")
    (test_set / "etc").symlink_to(outside)  # a sub-folder link out of the data folder
    (test_set / "zero.csv").symlink_to("/dev/zero")
    os.mkfifo(test_set / "pipe.csv")
    monkeypatch.setenv("CRASHDASH_DATA_DIR", str(data))
    return data


def test_entry_files_stay_in_the_folder_and_never_open_devices(folder):
    start = time.perf_counter()
    got = data_entry_files(folder, "setA")
    assert time.perf_counter() - start < 5.0  # /dev/zero and the pipe are never opened
    assert dict(got.files) == {"test.csv": GOOD}
    assert sorted(got.left_out) == [
        "setA/escape.csv points outside the data folder; it is not read.",
        "setA/etc points outside the data folder; it is not read.",
        "setA/pipe.csv is a named pipe (FIFO), not a test file; it is not read.",
        "setA/zero.csv points outside the data folder; it is not read."]  # /dev/zero: outside, never opened
    assert dict(data_entry_files(folder, "pole.csv").files) == {"pole.csv": GOOD}


@pytest.mark.parametrize(("entry", "message"), [("out.csv", "points outside the data folder"),
                                                ("zeros.csv", "outside the data folder|character device"),
                                                ("../secret/passwd.csv", "points outside the data folder")])
def test_entries_out_of_the_folder_or_devices_are_refused_in_one_line(folder, entry, message):
    with pytest.raises(CrashDataError, match=message) as info:
        data_entry_files(folder, entry)
    assert "\n" not in str(info.value) and str(folder) not in str(info.value)


def _load(folder: Path, entry: str) -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.selectbox(key="folder_choice").set_value(folder.resolve() / entry).run()
    at.button[[b.label for b in at.button].index("Load")].click().run()
    assert not at.exception and not at.error, [e.value for e in at.error]
    assert at.session_state["test"]["kind"] == "folder"
    return at


def _report(at: AppTest) -> str:
    at.switch_page("pages/html_report.py").run()
    assert not at.exception, [e.value for e in at.exception]
    at.button(key="report_preview_button").click().run()
    frames = at.get("iframe")
    assert len(frames) == 1
    return frames[0].proto.srcdoc


def test_report_of_a_folder_test_hashes_only_its_files_inside_the_data_folder(folder):
    at = _load(folder, "setA")
    html = _report(at)
    warnings = [w.value for w in at.warning]
    assert "setA/escape.csv points outside the data folder; it is not read." in warnings
    assert hashlib.sha256(GOOD).hexdigest() in html
    assert "setA/etc points outside the data folder; it is not read." in warnings
    assert hashlib.sha256(SECRET).hexdigest() not in html and "escape.csv" not in html and "passwd" not in html

