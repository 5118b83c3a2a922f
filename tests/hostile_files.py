"""Hostile inputs built in memory, shared by the bounded-input tests and ``benchmarks/bench_read.py``."""

from __future__ import annotations

import struct
import zlib


def lying_zip(real_bytes: int, declared: int, name: bytes = b"data.csv", *, piece_lines: int = 10_000) -> bytes:
    """A zip whose one member's headers declare ``declared`` bytes but whose deflate stream holds ``real_bytes``.

    Parameters
    ----------
    real_bytes : bytes of CSV text in the deflate stream [B]
    declared : uncompressed size written in the local and central headers [B]
    name : the member's file name [-]
    piece_lines : lines of ``0.0001,1.0`` compressed per step (larger: fewer steps for a large stream) [-]
    """
    co = zlib.compressobj(9, zlib.DEFLATED, -15)
    piece = b"0.0001,1.0\n" * piece_lines
    comp, crc, left = bytearray(), 0, real_bytes
    while left > 0:
        part = piece[:left]
        left -= len(part)
        comp += co.compress(part)
        crc = zlib.crc32(part, crc)
    comp += co.flush()
    local = struct.pack("<4s5H3I2H", b"PK\x03\x04", 20, 0, 8, 0, 0, crc, len(comp), declared, len(name), 0) + name
    central = struct.pack("<4s6H3I5H2I", b"PK\x01\x02", 20, 20, 0, 8, 0, 0, crc, len(comp), declared, len(name),
                          0, 0, 0, 0, 0, 0) + name
    end = struct.pack("<4s4H2IH", b"PK\x05\x06", 0, 0, 1, 1, len(central), len(local) + len(comp), 0)
    return local + bytes(comp) + central + end
