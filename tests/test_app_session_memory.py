"""A closed session keeps no upload bytes outside the cache's budget (issue 19 §4): Streamlit keeps a disconnected
session's state for a reconnect, so its disconnect moves the bytes its shelf holds into the bounded cache; a session
that comes back takes them back, or is told to upload again when the cache needed the room; the C allocator is asked
to return freed memory."""

from __future__ import annotations

import platform
from collections.abc import Iterator
from typing import Any

import pytest

from crashdash.synth import kelvin_test_file

pytest.importorskip("streamlit")
from streamlit.runtime import caching  # noqa: E402
from streamlit.testing.v1 import AppTest  # noqa: E402

from pages._memcache import ByteBudgetCache, app_cache, trim_allocator  # noqa: E402
from tests.test_app import APP, _go, _upload  # noqa: E402
from tests.test_app_shelf import _fresh  # noqa: E402


def _disconnect(at: AppTest) -> None:
    """What Streamlit does to a session's own caches when its browser goes (``AppSession.clear_session_caches``, from
    ``disconnect_session``): the session-scoped resources are released, their ``on_release`` called."""
    caching.clear_session_resource_cache("test session id")  # AppTest's session id (its LocalScriptRunner's)


def _uploads_held_by_the_shelf(at: AppTest) -> dict[str, Any]:
    return {k: e["test"]["files"] for k, e in at.session_state["shelf"].items() if e["test"]["kind"] == "upload"}


@pytest.fixture()
def clean_cache() -> Iterator[ByteBudgetCache]:
    """An empty app cache, and no earlier AppTest's shelf still registered (every AppTest has the same session id)."""
    caching.clear_session_resource_cache("test session id")
    app_cache().clear()
    yield app_cache()
    caching.clear_session_resource_cache("test session id")
    app_cache().clear()


def test_a_disconnect_moves_the_uploads_into_the_cache_and_the_session_back_takes_them_back(
        clean_cache: ByteBudgetCache) -> None:
    at = _fresh()
    first = kelvin_test_file(seed=41, mass_kg=1100.0).encode()
    _upload(at, ("first.csv", first, "text/csv"))
    _upload(at, ("second.csv", kelvin_test_file(seed=42, mass_kg=1200.0).encode(), "text/csv"))
    held = _uploads_held_by_the_shelf(at)
    assert len(held) == 2 and all(files is not None for files in held.values())
    active = at.session_state["test"]["id"]

    _disconnect(at)

    assert set(_uploads_held_by_the_shelf(at).values()) == {None}  # the session's state holds no bytes now
    assert at.session_state["test"]["files"] is None  # the active test is the shelf's entry, not a copy
    for key, files in held.items():  # ... the bounded cache does, counted in its budget
        assert ("upload", key) in clean_cache
        assert clean_cache.get(("upload", key), lambda: pytest.fail("not cached")) is files

    at.run()  # the browser is back: the same session state, a new run
    assert not at.exception and not at.error, [e.value for e in at.error]
    assert at.session_state["test"]["id"] == active
    assert at.session_state["test"]["files"] == held[active]  # the entry took its bytes back
    clean_cache.clear()  # even with every parsed record gone, the test is read again from them
    _go(at, "pages/crash_pulse.py")
    assert not at.error, [e.value for e in at.error]
    assert at.session_state["test"]["files"] == {"second.csv": held[active]["second.csv"]}


def test_a_session_back_after_the_cache_needed_the_room_is_told_to_upload_again(clean_cache: ByteBudgetCache) -> None:
    at = _fresh()
    _upload(at, ("away.csv", kelvin_test_file(seed=43).encode(), "text/csv"))
    _disconnect(at)
    clean_cache.clear()  # other sessions' tests took the room: the bytes and the parsed record are gone

    _go(at, "pages/crash_pulse.py")
    errors = [e.value for e in at.error]
    assert any("away.csv" in e and "upload it again" in e for e in errors), errors
    _go(at, "pages/test_data.py")
    _upload(at, ("away.csv", kelvin_test_file(seed=43).encode(), "text/csv"))  # and uploading it again works
    _go(at, "pages/crash_pulse.py")
    assert not at.error, [e.value for e in at.error]
    assert at.session_state["test"]["files"] is not None


def test_a_disconnect_leaves_samples_alone_and_a_session_without_uploads_releases_nothing(
        clean_cache: ByteBudgetCache) -> None:
    at = _fresh()
    assert at.session_state["test"]["kind"] == "sample"
    _disconnect(at)
    assert not any(isinstance(key, tuple) and key[0] == "upload" for key in clean_cache._items)  # noqa: SLF001
    at.run()
    assert not at.exception and not at.error, [e.value for e in at.error]


def test_the_allocator_is_trimmed_after_an_upload_is_parsed_and_when_a_session_releases_its_uploads(
        clean_cache: ByteBudgetCache, monkeypatch: pytest.MonkeyPatch) -> None:
    import pages._shelf as shelf

    calls: list[str] = []

    def counted_trim() -> bool:
        calls.append("trim")
        return True

    monkeypatch.setattr(shelf, "trim_allocator", counted_trim)
    at = _fresh()
    assert calls == []
    _upload(at, ("trim.csv", kelvin_test_file(seed=44).encode(), "text/csv"))
    assert calls == ["trim"]
    at.run()  # a rerun without an upload does not trim
    assert calls == ["trim"]
    _disconnect(at)
    assert calls == ["trim", "trim"]


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc only")
def test_the_allocator_is_asked_to_return_free_memory_on_glibc() -> None:
    assert trim_allocator() is True


def test_app_py_run_bare_does_not_fail() -> None:
    """A process pool's spawned worker re-runs its parent's ``__main__`` (after an AppTest in the same process, app.py)
    without a Streamlit session: the hold on this session's uploads must not raise there (it did: the batch tests'
    workers died after the app tests)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, str(APP)], capture_output=True, text=True, timeout=120, cwd=APP.parent)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "session-scoped cache" not in done.stderr
