"""Fuzz tools: every reader is fed bad input and may only raise SemgestError, quickly.

``attempt`` runs one input and tallies it per reader; the table of inputs tried, clean
errors, crashes and hangs is printed at the end of the run."""

from __future__ import annotations

import json
import resource
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import pytest

from semgest.errors import SemgestError

HANG_SECONDS = 5.0  # one input of a fuzz case; every honest one takes milliseconds
MAX_RSS_GROWTH_GB = 1.0  # what one fuzz test may add to the process's peak

TALLY: dict[str, Counter] = defaultdict(Counter)


def attempt(reader: str, fn, *args, **kwargs):
    """Run ``fn`` on one input; return its value, or the SemgestError it raised. Anything
    else it raises fails the test (after being counted as a crash)."""
    tally = TALLY[reader]
    tally["tried"] += 1
    start = time.perf_counter()
    try:
        value = fn(*args, **kwargs)
        tally["accepted"] += 1
        return value
    except SemgestError as exc:
        tally["clean errors"] += 1
        assert str(exc).strip(), "an error needs a message"
        return exc
    except Exception:
        tally["crashes"] += 1
        raise
    finally:
        seconds = time.perf_counter() - start
        if seconds > HANG_SECONDS:
            tally["hangs"] += 1
            pytest.fail(f"{reader}: one input took {seconds:.1f} s")


def peak_rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # Linux: kB


def write_json(path: Path, value) -> Path:
    path.write_text(json.dumps(value))
    return path


def rng_bytes(seed: int, n: int) -> bytes:
    return np.random.default_rng(seed).integers(0, 256, n, dtype=np.uint8).tobytes()


# -- mutations ------------------------------------------------------------------------------
EXTREMES = [b"nan", b"inf", b"-inf", b"1e308", b"-1e309", b"1e-320", b"99999999999999999999",
            b"-0", b"0x10", b"1_0", b"", b"\x00", b"\xff\xfe", b"\x1b[31m", "\u202e".encode()]


def mutate(data: bytes, seed: int) -> bytes:
    """One to three random edits of ``data``: flipped bytes, a cut, a repeated or deleted
    slice, junk inserted, or a number replaced by an extreme value."""
    rng = np.random.default_rng(seed)
    out = bytearray(data)
    for _ in range(int(rng.integers(1, 4))):
        if not out:
            out += b"x"
        op = int(rng.integers(0, 6))
        a = int(rng.integers(0, len(out)))
        b = min(len(out), a + int(rng.integers(1, 64)))
        if op == 0:
            for k in rng.integers(0, len(out), int(rng.integers(1, 8))):
                out[int(k)] = int(rng.integers(0, 256))
        elif op == 1:
            del out[a:]
        elif op == 2:
            out[a:a] = out[a:b] * int(rng.integers(2, 50))
        elif op == 3:
            del out[a:b]
        elif op == 4:
            out[a:a] = rng.integers(0, 256, int(rng.integers(1, 32)), dtype=np.uint8).tobytes()
        else:
            out[a:b] = EXTREMES[int(rng.integers(0, len(EXTREMES)))]
    return bytes(out)


# -- a small BVH -----------------------------------------------------------------------------
ROT = "CHANNELS 3 Zrotation Xrotation Yrotation"
ROOT6 = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"


def bvh_text(joints: int = 2, frames: int = 2, frame_time: str = "0.033333",
             chain: bool = True, row: str | None = None) -> str:
    lines = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0", ROOT6]
    for k in range(1, joints):
        lines += [f"JOINT j{k}", "{", "OFFSET 0 1 0", ROT]
        if not chain:
            lines.append("}")
    lines += ["}"] * ((joints - 1 if chain else 0) + 1)
    channels = 6 + 3 * (joints - 1)
    row = row if row is not None else " ".join(["0.5"] * channels)
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {frame_time}"] + [row] * frames
    return "\n".join(lines) + "\n"


