"""The channel between the grader and the sandboxed child that runs a student's code.

Frames are an 8-byte big-endian length followed by UTF-8 JSON. Only plain data crosses: None,
bool, int, float (NaN and inf included), str, lists, tuples, dicts with string keys, and numpy
arrays of numeric or bool dtype (sent as raw bytes with dtype and shape). Nothing is unpickled and
nothing received is executed, so whatever the child writes (a student's code can write on the
channel too) can at worst be a wrong value or a malformed frame, never a verdict or code run by
the grader.

A callable given as an argument by the grader travels as {"__callback__": id}: the child calls it
back through the channel (the grader evaluates it and replies), so a check can pass a force law
such as `lambda x: -omega**2 * x` to a student's integrator.
"""
from __future__ import annotations

import base64
import json
import os
import select
import struct
import time

import numpy as np

MAX_FRAME = 256 * 1024 * 1024      # bytes: a trajectory of a few thousand grains fits many times
_KINDS = "biuf"                    # numpy dtype kinds that may cross: bool, int, unsigned, float


class ChannelError(RuntimeError):
    """A malformed, oversized or missing frame; or the other end closed the channel."""


class ChannelTimeout(ChannelError):
    """No frame within the allowed time."""


def encode(value, callbacks=None):
    """Plain data for JSON; callables are registered in `callbacks` (a list) when given."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, np.generic):
        return encode(value.item(), callbacks)
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in _KINDS:
            raise TypeError(f"an array of dtype {value.dtype} cannot cross the grading channel "
                            f"(numbers and booleans only)")
        arr = value if value.flags.c_contiguous else value.copy(order="C")   # (ascontiguousarray makes 0-d 1-d)
        return {"__array__": arr.dtype.str, "shape": list(arr.shape),
                "data": base64.b64encode(arr.tobytes()).decode("ascii")}
    if isinstance(value, tuple):
        return {"__tuple__": [encode(v, callbacks) for v in value]}
    if isinstance(value, list):
        return [encode(v, callbacks) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("only dicts with string keys cross the grading channel")
        if any(k.startswith("__") for k in value):
            raise TypeError("dict keys starting with '__' are reserved by the grading channel")
        return {k: encode(v, callbacks) for k, v in value.items()}
    if callable(value) and callbacks is not None:
        callbacks.append(value)
        return {"__callback__": len(callbacks) - 1}
    raise TypeError(f"a {type(value).__name__} cannot cross the grading channel: return numbers, "
                    f"strings, lists, tuples, dicts or numpy arrays")


def decode(value, make_callback=None):
    """The inverse of encode; {"__callback__": id} becomes make_callback(id) (refused without it)."""
    if isinstance(value, list):
        return [decode(v, make_callback) for v in value]
    if not isinstance(value, dict):
        if value is None or isinstance(value, (bool, int, float, str)):
            return value
        raise ChannelError(f"unexpected {type(value).__name__} in a frame")
    if "__array__" in value:
        dtype = np.dtype(str(value["__array__"]))
        if dtype.kind not in _KINDS:
            raise ChannelError(f"array dtype {dtype} refused")
        shape = tuple(int(s) for s in value["shape"])
        if any(s < 0 for s in shape):
            raise ChannelError(f"array shape {shape} refused")
        raw = base64.b64decode(value["data"], validate=True)
        if len(raw) != dtype.itemsize * int(np.prod(shape, dtype=np.int64)):
            raise ChannelError(f"array of shape {shape} and dtype {dtype}: {len(raw)} bytes do not match")
        return np.frombuffer(raw, dtype=dtype).reshape(shape).copy()
    if "__tuple__" in value:
        return tuple(decode(v, make_callback) for v in value["__tuple__"])
    if "__callback__" in value:
        if make_callback is None:
            raise ChannelError("a callback where none is accepted")
        return make_callback(int(value["__callback__"]))
    if any(k.startswith("__") for k in value):
        raise ChannelError(f"unknown reserved key in {sorted(value)[:3]}")
    return {str(k): decode(v, make_callback) for k, v in value.items()}


def send(fd: int, message: dict) -> None:
    data = json.dumps(message, allow_nan=True).encode("utf-8")
    if len(data) > MAX_FRAME:
        raise ChannelError(f"a frame of {len(data)} bytes is over the limit of {MAX_FRAME}")
    buf = struct.pack(">Q", len(data)) + data
    view = memoryview(buf)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _read_exact(fd: int, n: int, deadline: float | None) -> bytes:
    chunks, got = [], 0
    while got < n:
        if deadline is not None:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ChannelTimeout("no reply in time")
            ready, _, _ = select.select([fd], [], [], left)
            if not ready:
                raise ChannelTimeout("no reply in time")
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            raise ChannelError("the other end closed the channel")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def receive(fd: int, timeout: float | None = None) -> dict:
    """The next frame as a dict (its values still encoded: call decode on them)."""
    deadline = None if timeout is None else time.monotonic() + timeout
    (size,) = struct.unpack(">Q", _read_exact(fd, 8, deadline))
    if size > MAX_FRAME:
        raise ChannelError(f"a frame announced as {size} bytes is over the limit of {MAX_FRAME}")
    try:
        message = json.loads(_read_exact(fd, size, deadline).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ChannelError(f"a frame that is not JSON ({exc})") from None
    if not isinstance(message, dict) or not isinstance(message.get("op"), str):
        raise ChannelError("a frame without an 'op'")
    return message
