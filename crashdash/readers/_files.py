"""File sets the readers work on (one file, a folder, uploaded bytes, a zip's members) and text decoding."""

from __future__ import annotations

import io
import os
import re
import stat
import zipfile
from collections.abc import Callable, Mapping, Sequence
from functools import cached_property
from pathlib import Path, PurePosixPath

from crashdash.errors import CrashDataError
from crashdash.limits import format_mb, max_file_bytes, max_upload_bytes

MAX_ZIP_MEMBERS: int = 5000
"""Most members a zip upload may have."""

MAX_FOLDER_ENTRIES: int = 20000
"""Most directory entries scanned when listing a test folder (guards against pointing at a huge tree)."""

TEXT_SUFFIXES: tuple[str, ...] = (".csv", ".tsv", ".txt", ".dat", ".asc", ".prn", ".tab")
"""File name endings taken to be delimited text."""

_CHUNK_BYTES = 1 << 20
_ZIP_MAGIC = b"PK\x03\x04"
_EMPTY_ZIP_MAGIC = b"PK\x05\x06"
_OLE_MAGIC = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"
_CONTROL = frozenset((*range(1, 9), *range(14, 27), *range(28, 32)))
_NOT_CONTROL = bytes(b for b in range(256) if b not in _CONTROL)


class FileSet:
    """A set of named files a reader can sniff and read.

    Parameters
    ----------
    label : what to call the input in messages (file, folder or upload name) [-]
    names : relative POSIX paths of every file in the set [-]; a callable is evaluated lazily on first use
    read : returns the bytes of one file, given its name [-]
    primary : the file the user pointed at, ``None`` for a folder or a multi-file upload [-]
    """

    def __init__(self, label: str, names: Sequence[str] | Callable[[], Sequence[str]],
                 read: Callable[[str], bytes], primary: str | None) -> None:
        self.label = label
        self._names = names
        self._read = read
        self.primary = primary

    @cached_property
    def names(self) -> tuple[str, ...]:
        """Every file in the set (relative POSIX paths), sorted."""
        names = self._names() if callable(self._names) else self._names
        return tuple(sorted(names))

    def read(self, name: str) -> bytes:
        """The bytes of one file of the set (the last file read is kept, so sniffing and reading it read it once)."""
        last = getattr(self, "_last", None)
        if last is not None and last[0] == name:
            return last[1]
        self._last = None  # let the previous file go before reading the next
        data = self._read(name)
        self._last = (name, data)
        return data

    def take(self, name: str) -> bytes:
        """Like :meth:`read`, but the set keeps no reference: the caller may free the bytes as soon as it is done."""
        data = self.read(name)
        self._last = None
        return data

    def one_with_suffix(self, suffix: str, kind: str) -> str | None:
        """The one file of the set whose name ends with ``suffix`` (any case), or ``None`` when there is none.

        Parameters
        ----------
        suffix : name ending, e.g. ``".ev5"`` [-]
        kind : what to call such files in the message, e.g. ``"EV5 files"`` [-]

        Raises
        ------
        CrashDataError
            When the user pointed at no file and the set holds several such files.
        """
        if self.primary is not None:
            return self.primary if self.primary.lower().endswith(suffix) else None
        found = [n for n in self.names if n.lower().endswith(suffix)]
        if len(found) > 1:
            raise CrashDataError(f"{self.label} holds several {kind} ({', '.join(found[:4])}); point at one of them.")
        return found[0] if found else None

    def numbered_files(self, stem: str) -> dict[int, str]:
        """The channel files ``<stem>.NNN`` of the set (any folder, any case), by channel number (first found wins).

        Parameters
        ----------
        stem : file name stem shared by the header and its channel files, e.g. ``"v01234"`` [-]
        """
        pattern = re.compile(rf"{re.escape(stem.lower())}\.(\d{{3}})")
        present: dict[int, str] = {}
        for name in self.names:
            m = pattern.fullmatch(PurePosixPath(name).name.lower())
            if m:
                present.setdefault(int(m.group(1)), name)
        return present

    def text_files(self) -> list[str]:
        """Names whose ending marks them as delimited text (``.csv``, ``.tsv``, ``.txt`` …)."""
        return [n for n in self.names if n.lower().endswith(TEXT_SUFFIXES)]

    @classmethod
    def from_folder(cls, folder: Path, *, primary: str | None, label: str, root: Path | None = None) -> FileSet:
        """Files of a folder on disk (and of its sub-folders, two levels deep).

        Only regular files are listed and read (devices, pipes and sockets are refused before any byte is read), each
        one up to :func:`crashdash.limits.max_file_bytes`.

        Parameters
        ----------
        folder : the folder [-]
        primary : name of the file the user pointed at inside it, or ``None`` [-]
        label : name for messages [-]
        root : when given, every file must resolve (symbolic links followed) to a place inside this folder; others
            are left out of the listing and refused when read (a server's data folder) [-]
        """
        inside = None if root is None else Path(root).resolve()

        def allowed(path: Path) -> bool:
            return inside is None or is_inside(path, inside)

        def list_names() -> list[str]:
            found: list[str] = []
            budget = MAX_FOLDER_ENTRIES
            stack: list[tuple[Path, str, int]] = [(folder, "", 0)]
            while stack and budget > 0:
                here, prefix, depth = stack.pop()
                try:
                    entries = list(os.scandir(here))
                except OSError:
                    continue
                for entry in entries[:budget]:
                    budget -= 1
                    try:
                        if entry.is_file() and allowed(Path(entry.path)):
                            found.append(prefix + entry.name)
                        elif (entry.is_dir() and depth < 2 and not entry.name.startswith(".")
                              and allowed(Path(entry.path))):
                            stack.append((Path(entry.path), prefix + entry.name + "/", depth + 1))
                    except OSError:
                        continue
            return found

        def read(name: str) -> bytes:
            path = folder / name
            shown = PurePosixPath(name).name
            if not allowed(path):
                raise CrashDataError(f"{shown} points outside the data folder; it is not read.")
            return read_regular_file(path, label=shown)

        return cls(label, list_names, read, primary)

    @classmethod
    def from_mapping(cls, files: Mapping[str, bytes], *, label: str) -> FileSet:
        """Uploaded files (name → bytes). One file becomes the primary file; several form a set.

        Parameters
        ----------
        files : file name (may contain ``/``) → content [-]
        label : name for messages [-]
        """
        clean = {str(PurePosixPath(str(k).replace("\\", "/"))).lstrip("/"): bytes(v) for k, v in files.items()}
        primary = next(iter(clean)) if len(clean) == 1 else None

        def read(name: str) -> bytes:
            return clean[name]

        return cls(label, list(clean), read, primary)


def is_inside(path: Path, folder: Path) -> bool:
    """True when ``path``, with every symbolic link resolved, lies inside ``folder`` (itself resolved) [-]."""
    try:
        return Path(path).resolve().is_relative_to(Path(folder).resolve())
    except (OSError, RuntimeError):  # a link loop
        return False


def file_kind(mode: int) -> str:
    """What a file of this ``st_mode`` is, for messages: ``"a character device"``, ``"a named pipe (FIFO)"`` …"""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def refuse_non_regular(path: Path, *, label: str) -> os.stat_result:
    """The ``stat`` of ``path`` (links followed) when it is a regular file, else a one-line refusal; reads no byte.

    Parameters
    ----------
    path : the file [-]
    label : its name, for messages [-]

    Raises
    ------
    CrashDataError
        For a missing or unreadable path, or one that is a device, pipe, socket or folder.
    """
    try:
        info = os.stat(path)
    except OSError as exc:
        raise CrashDataError(f"Cannot read {label}: {exc.strerror or exc}.") from None
    if not stat.S_ISREG(info.st_mode):
        raise CrashDataError(f"{label} is {file_kind(info.st_mode)}, not a regular file; give a crash-test file "
                             "or folder.")
    return info


def too_large(label: str, size: float, limit: int, what: str = "is") -> CrashDataError:
    """The one-line refusal of an input over a size limit (naming the setting that raises it)."""
    return CrashDataError(f"{label} {what} {'more than ' if what != 'is' else ''}{format_mb(size)}, over the "
                          f"{format_mb(limit)} limit of one file (setting CRASHDASH_MAX_FILE_MB).")


def read_regular_file(path: Path, *, label: str, limit: int | None = None) -> bytes:
    """The bytes of a regular file, refusing devices, pipes and sockets before reading and stopping at the limit.

    The limit holds for the bytes actually read, whatever size the file system reports (a file may grow while it
    is read; ``/proc`` files report 0).

    Parameters
    ----------
    path : the file [-]
    label : its name, for messages [-]
    limit : most bytes accepted [bytes]; default :func:`crashdash.limits.max_file_bytes`

    Raises
    ------
    CrashDataError
        For a file that is missing, unreadable, not a regular file or larger than the limit.
    """
    limit = max_file_bytes() if limit is None else limit
    info = refuse_non_regular(path, label=label)
    if info.st_size > limit:
        raise too_large(label, info.st_size, limit)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
        with os.fdopen(fd, "rb", buffering=0) as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # replaced between stat and open
                raise CrashDataError(f"{label} is not a regular file; give a crash-test file or folder.")
            data = fh.read(info.st_size + 1) if info.st_size else b""
            if len(data) <= info.st_size and info.st_size:
                return data
            buf = io.BytesIO()
            buf.write(data)
            while chunk := fh.read(_CHUNK_BYTES):
                buf.write(chunk)
                if buf.tell() > limit:
                    raise too_large(label, buf.tell(), limit, what="grew to")
            return buf.getvalue()
    except OSError as exc:
        raise CrashDataError(f"Cannot read {label}: {exc.strerror or exc}.") from None


def is_zip_archive(data: bytes) -> bool:
    """True for a zip archive that is a container of files, not an Office/OpenDocument file."""
    return data[:4] in (_ZIP_MAGIC, _EMPTY_ZIP_MAGIC) and office_kind(data) is None


def office_kind(data: bytes) -> str | None:
    """``"xlsx"``, ``"ods"``, ``"docx"`` … when the bytes are a zipped office document, else ``None``."""
    if data[:4] not in (_ZIP_MAGIC, _EMPTY_ZIP_MAGIC):
        return None
    head = data[:65536]
    if b"mimetypeapplication/vnd.oasis.opendocument.spreadsheet" in head:
        return "ods"
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            names = set(zf.namelist())
    except (zipfile.BadZipFile, OSError, ValueError, EOFError):
        return None
    if "[Content_Types].xml" in names:
        if any(n.startswith("xl/") for n in names):
            return "xlsx"
        if any(n.startswith("word/") for n in names):
            return "docx"
        return "office"
    if "mimetype" in names and any(n == "content.xml" for n in names):
        return "ods"
    return None


def expand_zip(data: bytes, *, label: str, limit: int | None = None) -> dict[str, bytes]:
    """The files inside a zip archive (folders, hidden files and macOS resource forks left out).

    Members are unpacked in 1 MiB pieces and counted as they come: the limits hold for the bytes actually unpacked,
    so a member whose header understates its size stops at the limit (the declared sizes only allow an early
    refusal).

    Parameters
    ----------
    data : the zip archive [-]
    label : its name, for messages [-]
    limit : most bytes all members may unpack to together [bytes]; default
        :func:`crashdash.limits.max_upload_bytes`. Each member is also held to
        :func:`crashdash.limits.max_file_bytes`.

    Raises
    ------
    CrashDataError
        For a corrupt, encrypted, empty or implausibly large archive.
    """
    total_limit = max_upload_bytes() if limit is None else limit
    member_limit = min(max_file_bytes(), total_limit)
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            infos = [i for i in zf.infolist() if not i.is_dir()]
            infos = [i for i in infos if not i.filename.startswith("__MACOSX/")
                     and not PurePosixPath(i.filename).name.startswith(".")]
            if len(infos) > MAX_ZIP_MEMBERS:
                raise CrashDataError(f"{label} holds {len(infos)} files; a crash-test set has at most a few hundred.")
            if not infos:
                raise CrashDataError(f"{label} is an empty zip archive.")
            declared = sum(i.file_size for i in infos)
            if declared > total_limit:
                raise CrashDataError(f"{label} unpacks to {format_mb(declared)}, over the {format_mb(total_limit)} "
                                     "limit of one upload (setting CRASHDASH_MAX_UPLOAD_MB).")
            out: dict[str, bytes] = {}
            total = 0
            for info in infos:
                buf = io.BytesIO()
                with zf.open(info) as member:
                    while chunk := member.read(_CHUNK_BYTES):
                        buf.write(chunk)
                        total += len(chunk)
                        if buf.tell() > member_limit:
                            raise CrashDataError(
                                f"{label}: {PurePosixPath(info.filename).name} unpacks to more than "
                                f"{format_mb(member_limit)} (its header says {format_mb(info.file_size)}), over the "
                                "limit of one file (setting CRASHDASH_MAX_FILE_MB).")
                        if total > total_limit:
                            raise CrashDataError(f"{label} unpacks to more than {format_mb(total_limit)}, over the "
                                                 "limit of one upload (setting CRASHDASH_MAX_UPLOAD_MB).")
                out[info.filename] = buf.getvalue()
            return out
    except CrashDataError:
        raise
    except RuntimeError as exc:  # encrypted member
        raise CrashDataError(f"Cannot unpack {label}: {exc}; upload an unencrypted zip.") from None
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, NotImplementedError, zipfile.LargeZipFile) as exc:
        raise CrashDataError(f"{label} is not a readable zip archive ({exc}); re-create the zip or upload the "
                             "files themselves.") from None


def binary_kind(data: bytes) -> str | None:
    """Describe bytes that are clearly not text (``"an Excel .xlsx workbook"`` …), ``None`` when they may be text."""
    kind = office_kind(data)
    if kind == "xlsx":
        return "an Excel .xlsx workbook"
    if kind == "ods":
        return "an OpenDocument spreadsheet (.ods)"
    if kind is not None:
        return f"an office document (.{kind})"
    if data[:4] in (_ZIP_MAGIC, _EMPTY_ZIP_MAGIC):
        return "a zip archive"
    if data[:8] == _OLE_MAGIC:
        return "a legacy Excel .xls (OLE) file"
    if data[:5] == b"%PDF-":
        return "a PDF document"
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return None  # UTF-16 text with a byte-order mark
    head = data[:65536]
    if b"\x00" in head:
        return "binary data (it contains NUL bytes)"
    controls = len(head.translate(None, _NOT_CONTROL))
    if head and controls > 0.01 * len(head):
        return "binary data (it contains control characters)"
    return None


def is_blank(data: bytes) -> bool:
    """True for empty or all-whitespace bytes (without copying them)."""
    return not data or data.isspace()


def refuse_not_text(data: bytes, *, label: str) -> None:
    """Refuse an empty file or one that is not text (spreadsheet, zip, NUL bytes …), naming the fix; reads the head.

    Parameters
    ----------
    data : file content [-]
    label : file name, for messages [-]

    Raises
    ------
    CrashDataError
        For an empty or a binary file.
    """
    if is_blank(data):
        raise CrashDataError(f"{label} is empty.")
    kind = binary_kind(data)
    if kind is not None:
        fix = "save the sheet as CSV and load that" if "sheet" in kind or "Excel" in kind else \
            "export the data as CSV/text"
        raise CrashDataError(f"{label} is {kind}, not a text file: {fix}.")


def decode_text(data: bytes, *, label: str) -> str:
    """Decode a text file: UTF-8 (with or without BOM), UTF-16 with BOM, else Windows-1252.

    ``data`` and ``label`` as for :func:`refuse_not_text`, which it calls first (and whose error it raises).
    """
    refuse_not_text(data, label=label)
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError:
            raise CrashDataError(f"{label} starts like UTF-16 text but does not decode; save it as UTF-8.") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("cp1252", errors="replace")
