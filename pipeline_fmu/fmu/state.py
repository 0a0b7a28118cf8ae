"""The serialized FMU state: plain data, read without running any code.

A state is a flat dict of named numpy arrays (float64 or int64; floats as 0-d arrays),
stamped with the GUID of the FMU that saved it and a digest of its scene. Layout
(little-endian), :data:`HEADER_SIZE` bytes of header, then the body:

======  =====  ==========================================================================
offset  bytes  field
======  =====  ==========================================================================
0       8      magic ``b"PIPEFMUS"``
8       4      u32 format version (:data:`FORMAT_VERSION`)
12      4      u32 header size (:data:`HEADER_SIZE`)
16      8      u64 total size of the blob (header + body)
24      4      u32 CRC-32 (zlib's) of the body
28      4      u32 length of the manifest (the first part of the body)
32      40     the FMU's GUID, ASCII, NUL padded
72      32     sha256 of the scene (:func:`pipeline_fmu.fmu.resources.scene_digest`)
104     24     zero
======  =====  ==========================================================================

The body is a JSON manifest ``{"arrays": [[name, dtype, shape], ...]}`` followed by the
raw bytes of each array in manifest order (C order; dtype ``<f8`` or ``<i8`` only).
:func:`decode` checks the header first (magic, version, sizes, the expected GUID and
scene digest, the CRC of the body), then the manifest (types, shapes, that the arrays
fill the body exactly), and raises :class:`StateFormatError` with the reason; it uses
only ``struct``, ``json`` and ``numpy.frombuffer`` (no pickle, no zip, no
decompression), so a hostile blob can at worst be rejected. The FMU reads its states
with it (``fmi2DeSerializeFMUstate``:
:meth:`pipeline_fmu.fmu.slave.SlaveCore.state_from_bytes`).
"""
from __future__ import annotations

import json
import struct
import zlib
from dataclasses import dataclass

import numpy as np

MAGIC = b"PIPEFMUS"
FORMAT_VERSION = 1
HEADER_SIZE = 128
GUID_BYTES = 40
DIGEST_BYTES = 32
MAX_STATE_BYTES = 1 << 30  # 1 GiB: far above any line's state (~300 B per body)
MAX_MANIFEST_BYTES = 1 << 20
MAX_ARRAYS = 4096
DTYPES = {"<f8": np.dtype("<f8"), "<i8": np.dtype("<i8")}
_HEADER = struct.Struct("<8sIIQII40s32s24s")
assert _HEADER.size == HEADER_SIZE


class StateFormatError(ValueError):
    """The bytes are not a state this code can read (the message says why)."""


@dataclass(frozen=True)
class DecodedState:
    guid: str
    scene_digest: bytes
    arrays: dict[str, np.ndarray]


def encode(arrays: dict[str, np.ndarray], guid: str, scene_digest: bytes) -> bytes:
    """The blob of ``arrays`` (name -> array of float64 or int64 values)."""
    g = guid.encode("ascii")
    if len(g) > GUID_BYTES:
        raise ValueError(f"GUID {guid!r} longer than {GUID_BYTES} bytes")
    if len(scene_digest) != DIGEST_BYTES:
        raise ValueError("the scene digest must be a sha256 (32 bytes)")
    manifest, parts = [], []
    for name, value in arrays.items():
        a = np.asarray(value)
        dtype = "<i8" if a.dtype.kind in "iub" else "<f8"
        a = np.array(a, dtype=DTYPES[dtype], order="C")
        manifest.append([str(name), dtype, list(a.shape)])
        parts.append(a.tobytes())
    head = json.dumps({"arrays": manifest}, separators=(",", ":")).encode("utf-8")
    body = head + b"".join(parts)
    total = HEADER_SIZE + len(body)
    header = _HEADER.pack(MAGIC, FORMAT_VERSION, HEADER_SIZE, total,
                          zlib.crc32(body) & 0xFFFFFFFF, len(head), g, scene_digest,
                          b"\0" * 24)
    return header + body


def decode(data: bytes, guid: str | None = None,
           scene_digest: bytes | None = None) -> DecodedState:
    """The state in ``data``; :class:`StateFormatError` if it is not a well-formed blob
    of this format, or (when given) not one of the FMU with ``guid`` or of the scene
    with ``scene_digest``. Nothing after the header is read before the whole header
    (and the CRC of the body) checked out."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise StateFormatError(f"expected bytes, got {type(data).__name__}")
    data = bytes(data)
    n = len(data)
    if n == 0:
        raise StateFormatError("the serialized state is empty")
    if n < HEADER_SIZE:
        raise StateFormatError(f"the serialized state is {n} bytes, shorter than the "
                               f"{HEADER_SIZE}-byte header (truncated, or not a "
                               f"pipeline_fmu state)")
    if n > MAX_STATE_BYTES:
        raise StateFormatError(f"the serialized state is {n} bytes, above the limit of "
                               f"{MAX_STATE_BYTES}")
    magic, version, hsize, total, crc, mlen, guid_field, digest, _ = \
        _HEADER.unpack_from(data)
    if magic != MAGIC:
        raise StateFormatError("not a pipeline_fmu state (its first 8 bytes are not "
                               "b'PIPEFMUS')")
    if version != FORMAT_VERSION:
        raise StateFormatError(f"state format version {version}; this FMU reads version "
                               f"{FORMAT_VERSION} only")
    if hsize != HEADER_SIZE:
        raise StateFormatError(f"header size {hsize} != {HEADER_SIZE}")
    if total != n:
        what = "truncated" if n < total else "oversized (trailing bytes)"
        raise StateFormatError(f"the serialized state is {n} bytes but its header says "
                               f"{total}: {what}")
    try:
        guid_text = guid_field.rstrip(b"\0").decode("ascii")
    except UnicodeDecodeError:
        raise StateFormatError("the state's GUID field is not ASCII") from None
    if guid is not None and guid_text != guid:
        raise StateFormatError(f"the state was saved by another FMU (GUID {guid_text!r}, "
                               f"this FMU is {guid})")
    if scene_digest is not None and bytes(digest) != scene_digest:
        raise StateFormatError("the state was saved for another scene (its scene digest "
                               "differs from this FMU's)")
    body = memoryview(data)[HEADER_SIZE:]
    if zlib.crc32(body) & 0xFFFFFFFF != crc:
        raise StateFormatError("checksum mismatch: the serialized state is corrupted")
    if not 0 < mlen <= min(MAX_MANIFEST_BYTES, len(body)):
        raise StateFormatError(f"manifest length {mlen} out of range")
    try:
        manifest = json.loads(bytes(body[:mlen]).decode("utf-8"))
        entries = manifest["arrays"]
        if not isinstance(entries, list) or len(entries) > MAX_ARRAYS:
            raise TypeError("arrays")
    except (UnicodeDecodeError, ValueError, TypeError, KeyError):
        raise StateFormatError("the state's manifest is not valid") from None
    arrays: dict[str, np.ndarray] = {}
    pos = mlen
    for entry in entries:
        if not (isinstance(entry, list) and len(entry) == 3 and isinstance(entry[0], str)
                and entry[1] in DTYPES and isinstance(entry[2], list) and len(entry[2]) <= 8
                and all(type(d) is int and 0 <= d < (1 << 31) for d in entry[2])):
            raise StateFormatError(f"bad manifest entry {str(entry)[:80]}")
        name, dtype, shape = entry
        if name in arrays:
            raise StateFormatError(f"array {name!r} appears twice")
        count = 1
        for d in shape:
            count *= d
        nbytes = count * DTYPES[dtype].itemsize
        if pos + nbytes > len(body):
            raise StateFormatError(f"array {name!r} runs past the end of the state")
        arrays[name] = np.frombuffer(body, dtype=DTYPES[dtype], count=count,
                                     offset=pos).reshape(tuple(shape)).copy()
        pos += nbytes
    if pos != len(body):
        raise StateFormatError(f"{len(body) - pos} bytes after the last array")
    return DecodedState(guid_text, bytes(digest), arrays)


__all__ = ["DTYPES", "DecodedState", "FORMAT_VERSION", "HEADER_SIZE", "MAGIC",
           "MAX_STATE_BYTES", "StateFormatError", "decode", "encode"]


class FmuState:
    """One saved state of an FMU instance (what ``fmi2GetFMUstate`` hands out): named
    arrays (copies), the GUID of the FMU and the digest of its scene."""

    def __init__(self, arrays: dict[str, np.ndarray], guid: str, digest: bytes):
        self.arrays = arrays
        self.guid = guid
        self.scene_digest = digest

    def to_bytes(self) -> bytes:
        """The serialised state (:mod:`pipeline_fmu.fmu.state`; the FMU's binary keeps
        the bytes with the state, so this runs once per state)."""
        return encode(self.arrays, self.guid, self.scene_digest)
