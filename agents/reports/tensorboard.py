"""Scalars from TensorBoard event files, without TensorBoard: a report can draw a training curve.

An event file is a sequence of TFRecords (u64 length, u32 CRC, payload, u32 CRC), each payload
an ``Event`` protobuf: ``step`` (field 2) and ``summary`` (field 5) holding ``Value``s with a
``tag`` (1) and either ``simple_value`` (2, float) or a ``tensor`` (8) with ``float_val`` (5) /
``double_val`` (6). That is what SB3's logger (via ``torch.utils.tensorboard``) writes. A torn
last record (training still running) ends the read; CRCs are not checked.
"""

from __future__ import annotations

import struct
from pathlib import Path


def _varint(b: bytes, i: int) -> tuple[int, int]:
    out = shift = 0
    while True:
        c = b[i]
        i += 1
        out |= (c & 0x7F) << shift
        if c < 0x80:
            return out, i
        shift += 7


def _fields(b: bytes) -> list[tuple[int, int, object]]:
    """(field number, wire type, value) of one protobuf message; raises on garbage."""
    out: list[tuple[int, int, object]] = []
    i = 0
    while i < len(b):
        key, i = _varint(b, i)
        num, wt = key >> 3, key & 7
        if wt == 0:
            v, i = _varint(b, i)
            out.append((num, wt, v))
        elif wt == 1:
            out.append((num, wt, b[i:i + 8]))
            i += 8
        elif wt == 2:
            n, i = _varint(b, i)
            out.append((num, wt, b[i:i + n]))
            i += n
        elif wt == 5:
            out.append((num, wt, b[i:i + 4]))
            i += 4
        else:
            raise ValueError(f"unsupported wire type {wt}")
        if i > len(b):
            raise ValueError("truncated message")
    return out


def _tensor_value(b: bytes) -> float | None:
    for num, _wt, v in _fields(b):
        if num == 5:  # float_val: packed (wt 2) or not (wt 5)
            return float(struct.unpack("<f", v[:4])[0])  # type: ignore[index]
        if num == 6:
            return float(struct.unpack("<d", v[:8])[0])  # type: ignore[index]
    return None


def _records(path: Path) -> list[bytes]:
    data = path.read_bytes()
    out, i = [], 0
    while i + 12 <= len(data):
        (n,) = struct.unpack("<Q", data[i:i + 8])
        if i + 12 + n + 4 > len(data):
            break  # the record being written
        out.append(data[i + 12:i + 12 + n])
        i += 12 + n + 4
    return out


def read_scalars(log_dir: str | Path) -> dict[str, list[tuple[int, float]]]:
    """tag → [(step, value)] over every event file under ``log_dir``, sorted by step."""
    root = Path(log_dir)
    files = [root] if root.is_file() else sorted(root.glob("**/events.out.tfevents.*"))
    out: dict[str, list[tuple[int, float]]] = {}
    for f in files:
        for rec in _records(f):
            try:
                ev = _fields(rec)
            except (ValueError, IndexError):
                continue
            step = next((int(v) for n, wt, v in ev if n == 2 and wt == 0), 0)  # type: ignore[call-overload]
            for n, wt, summ in ev:
                if n != 5 or wt != 2:
                    continue
                for vn, vwt, val in _fields(summ):  # type: ignore[arg-type]
                    if vn != 1 or vwt != 2:
                        continue
                    tag, x = "", None
                    for fn, fwt, fv in _fields(val):  # type: ignore[arg-type]
                        if fn == 1 and fwt == 2:
                            tag = bytes(fv).decode("utf-8", "replace")  # type: ignore[arg-type]
                        elif fn == 2 and fwt == 5:
                            x = float(struct.unpack("<f", fv)[0])  # type: ignore[arg-type]
                        elif fn == 8 and fwt == 2:
                            x = _tensor_value(fv)  # type: ignore[arg-type]
                    if tag and x is not None:
                        out.setdefault(tag, []).append((step, x))
    return {k: sorted(v) for k, v in out.items()}
