"""BVH reading and writing.

Accepts any channel order per joint, 3 or 6 channels (any subset of the six), End Sites,
CRLF or LF line ends and scientific notation. Position channels replace the joint's
rest offset (what exporters such as MotionBuilder write). Every problem is reported as a
:class:`~semgest.errors.MotionFormatError` naming the file and line.

Files are written Y up, the character facing +Z, in centimetres unless ``units="m"``.
A root with position channels is written with ``OFFSET 0 0 0``: its channels hold the
absolute position, so readers that add the two (three.js) and readers that do not
(Blender, bvhio) put the feet on the same floor.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import ClassVar, NoReturn

import numpy as np

from semgest.errors import MotionFormatError
from semgest.io_utils import atomic_path
from semgest.motion.motion import Motion
from semgest.motion.rotations import euler_to_quat, quat_to_euler
from semgest.motion.skeleton import POSITION_CHANNELS, ROTATION_CHANNELS, Skeleton

_KNOWN_CHANNELS = set(POSITION_CHANNELS) | set(ROTATION_CHANNELS)
UNIT_SCALE = {"cm": 1.0, "m": 0.01}  # file units per centimetre
FRAMES_PER_PIECE = 1024  # frames formatted at a time when writing: bounds the text in memory

# Limits, checked before the arrays they size are allocated. Real rigs have at most a few
# hundred joints (faces included) nested a few dozen deep; capture runs at 24 to 480 fps.
MAX_JOINTS = 1000
MAX_DEPTH = 200
MIN_FPS, MAX_FPS = 1.0, 1000.0
MAX_FRAMES = 2_000_000  # over nine hours at 60 fps
MAX_VALUES = 200_000_000  # frames x channels: 1.6 GB of float64
MAX_ABS_VALUE = 1e7  # cm or degrees: 100 km, or 27,000 turns, is no motion


def load_bvh(path: str | Path, units: str = "cm") -> Motion:
    """Read a BVH file into a :class:`Motion` (rotations as quaternions, centimetres).

    ``units`` names the file's length unit (``cm`` or ``m``); metres are scaled to cm.
    """
    path = Path(path)
    scale = _unit_scale(units)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise MotionFormatError("file not found", path) from None
    except IsADirectoryError:
        raise MotionFormatError("is a directory, expected a BVH file", path) from None
    except OSError as exc:
        raise MotionFormatError(f"cannot be read ({exc.strerror or exc})", path) from None
    try:
        # utf-8-sig: a byte-order mark (written by some Windows tools) is not part of the text.
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MotionFormatError(
            f"not a text file (byte {exc.start} is not UTF-8)", path, f"line {line}"
        ) from None
    motion = parse_bvh(text, path)
    return motion if scale == 1.0 else scaled(motion, 1.0 / scale)


def scaled(motion: Motion, factor: float) -> Motion:
    """``motion`` with every length (offsets, End Sites, translations) times ``factor``."""
    skel = motion.skeleton
    skeleton = Skeleton(list(skel.names), skel.parents.copy(), skel.offsets * factor,
                        list(skel.channels), {k: v * factor for k, v in skel.end_sites.items()})
    local = None if motion.local_translations is None else motion.local_translations * factor
    return Motion(skeleton, motion.fps, motion.root_translation * factor,
                  motion.rotations.copy(), local)


def parse_bvh(text: str, path: str | Path = "<bvh>") -> Motion:
    lines = text.splitlines()
    skeleton, motion_line = _parse_hierarchy(lines, path)
    n_frames, frame_time, data_line = _parse_motion_header(lines, motion_line, path)
    values = _parse_frames(lines, data_line, n_frames, skeleton.num_channels, path)
    return _motion_from_channels(skeleton, values, _frame_rate(frame_time), path)


def _frame_rate(frame_time: float) -> float:
    """1 / frame time, snapped to a whole rate when the file rounded it (0.016667 -> 60)."""
    fps = 1.0 / frame_time
    whole = round(fps)
    return float(whole) if abs(fps - whole) < 0.01 else fps


# -- hierarchy ------------------------------------------------------------------------------
def _parse_hierarchy(lines: list[str], path) -> tuple[Skeleton, int]:
    """The skeleton of the HIERARCHY section and the index of the MOTION line."""
    parser = _HierarchyParser(path)
    for i, line in enumerate(lines):
        tok = line.split()
        if tok and parser.read(i, tok):
            return parser.skeleton(), i
    if not parser.names:
        raise MotionFormatError("file is empty, or has no ROOT joint", path, "line 1")
    raise MotionFormatError(
        "file ends before the MOTION section (truncated hierarchy?)", path, f"line {len(lines)}"
    )


END_SITE = -2  # on the stack of open blocks: an End Site, not a joint


class _HierarchyParser:
    """The joints, offsets, channels and End Sites read so far, line by line."""

    def __init__(self, path):
        self.path = path
        self.names: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[list[float]] = []
        self.channels: list[tuple[str, ...]] = []
        self.end_sites: dict[int, np.ndarray] = {}
        self.stack: list[int] = []  # open joints and End Sites
        self.pending: int | None = None  # joint (or END_SITE) whose "{" is expected next
        self.seen_root = False

    def fail(self, i: int, msg: str) -> NoReturn:
        raise MotionFormatError(msg, self.path, f"line {i + 1}")

    def skeleton(self) -> Skeleton:
        return Skeleton(self.names, self.parents, self.offsets, self.channels, self.end_sites)

    def read(self, i: int, tok: list[str]) -> bool:
        """Take one non-blank line; True at the MOTION line that ends the hierarchy."""
        key = tok[0]
        if self.pending is not None and key != "{":
            # Without this, the OFFSET and CHANNELS that follow would land on the parent.
            what = "End Site" if self.pending == END_SITE else self.names[self.pending]
            self.fail(i, f"expected '{{' after {what!r}")
        if key == "HIERARCHY":
            return False
        if key == "MOTION":
            if self.stack or self.pending is not None:
                self.fail(i, "MOTION before the hierarchy was closed (missing '}')")
            if not self.names:
                self.fail(i, "no ROOT joint before MOTION")
            return True
        step = self._STEPS.get(key)
        if step is None:
            self.fail(i, f"unexpected {key[:40]!r} in the hierarchy")
        step(self, i, tok)
        return False

    def joint(self, i: int, tok: list[str]) -> None:
        key, stack = tok[0], self.stack
        if len(tok) < 2:
            self.fail(i, f"{key} without a joint name")
        if key == "ROOT" and (self.seen_root or stack):
            self.fail(i, "a second ROOT (only one skeleton per file is supported)")
        if key == "JOINT" and not stack:
            self.fail(i, "JOINT outside of any ROOT")
        if stack and stack[-1] == END_SITE:
            self.fail(i, "JOINT inside an End Site")
        self.seen_root = True
        name = " ".join(tok[1:])
        if len(self.names) >= MAX_JOINTS:
            self.fail(i, f"more than {MAX_JOINTS} joints")
        if len(stack) >= MAX_DEPTH:
            self.fail(i, f"joints nested more than {MAX_DEPTH} deep")
        if name in self.names:
            self.fail(i, f"duplicate joint name {name!r}")
        self.names.append(name)
        self.parents.append(stack[-1] if stack else -1)
        self.offsets.append([0.0, 0.0, 0.0])
        self.channels.append(())
        self.pending = len(self.names) - 1

    def end_site(self, i: int, tok: list[str]) -> None:
        if not self.stack or self.stack[-1] == END_SITE:
            self.fail(i, "End Site outside of a joint")
        self.pending = END_SITE

    def open_block(self, i: int, tok: list[str]) -> None:
        if self.pending is None:
            self.fail(i, "'{' without a ROOT, JOINT or End Site before it")
        self.stack.append(self.pending)
        self.pending = None

    def close_block(self, i: int, tok: list[str]) -> None:
        if not self.stack:
            self.fail(i, "unbalanced '}'")
        self.stack.pop()

    def offset(self, i: int, tok: list[str]) -> None:
        if not self.stack:
            self.fail(i, "OFFSET outside of a joint")
        if len(tok) != 4:
            self.fail(i, f"OFFSET needs three numbers, got {len(tok) - 1}")
        try:
            off = [float(v) for v in tok[1:4]]
        except ValueError:
            self.fail(i, f"OFFSET values are not numbers: {' '.join(tok[1:4])[:60]!r}")
        if not all(math.isfinite(v) and abs(v) <= MAX_ABS_VALUE for v in off):
            self.fail(i, f"OFFSET needs three finite numbers of at most {MAX_ABS_VALUE:g}")
        if self.stack[-1] == END_SITE:
            self.end_sites[self.stack[-2]] = np.array(off)
        else:
            self.offsets[self.stack[-1]] = off

    def channel_list(self, i: int, tok: list[str]) -> None:
        if not self.stack or self.stack[-1] == END_SITE:
            self.fail(i, "CHANNELS outside of a joint")
        try:
            count = int(tok[1])
        except (IndexError, ValueError):
            self.fail(i, "CHANNELS needs a count")
        chans = tuple(tok[2:])
        if len(chans) != count:
            self.fail(i, f"CHANNELS says {count} but lists {len(chans)}")
        unknown = [c for c in chans if c not in _KNOWN_CHANNELS]
        if unknown:
            self.fail(i, f"unknown channel {unknown[0][:40]!r}")
        if len(set(chans)) != len(chans):
            self.fail(i, "a channel is listed twice")
        self.channels[self.stack[-1]] = chans

    _STEPS: ClassVar[dict[str, Callable]] = {"ROOT": joint, "JOINT": joint, "End": end_site,
                                              "{": open_block, "}": close_block,
                                              "OFFSET": offset, "CHANNELS": channel_list}


def _parse_motion_header(lines: list[str], start: int, path) -> tuple[int, float, int]:
    """``Frames:`` and ``Frame Time:`` after MOTION: (frame count, frame time, next line)."""
    header: dict[str, tuple[str, str]] = {}  # key -> (value, "line N")
    i = start + 1
    while i < len(lines) and len(header) < 2:
        line = lines[i].strip()
        i += 1
        if not line:
            continue
        key, _, value = line.partition(":")
        key = key.strip().lower()
        if key not in ("frames", "frame time"):
            missing = "'Frames:'" if "frames" not in header else "'Frame Time:'"
            raise MotionFormatError(
                f"expected {missing} after MOTION, got {line[:40]!r}", path, f"line {i}"
            )
        header[key] = (value.strip(), f"line {i}")
    if len(header) < 2:
        missing = "'Frames:'" if "frames" not in header else "'Frame Time:'"
        raise MotionFormatError(
            f"file ends before {missing} (truncated?)", path, f"line {len(lines)}"
        )
    return _frame_count(*header["frames"], path), _frame_time(*header["frame time"], path), i


def _frame_count(value: str, where: str, path) -> int:
    try:
        n_frames = int(value)
    except ValueError:
        msg = f"'Frames:' is not a whole number: {value[:40]!r}"
        raise MotionFormatError(msg, path, where) from None
    if n_frames < 0:
        raise MotionFormatError(f"negative frame count {n_frames}", path, where)
    if n_frames > MAX_FRAMES:
        raise MotionFormatError(f"{n_frames} frames, more than the {MAX_FRAMES} supported",
                                path, where)
    return n_frames


def _frame_time(value: str, where: str, path) -> float:
    try:
        frame_time = float(value)
    except ValueError:
        msg = f"'Frame Time:' is not a number: {value[:40]!r}"
        raise MotionFormatError(msg, path, where) from None
    if not (frame_time > 0 and math.isfinite(frame_time)):
        raise MotionFormatError(f"frame time must be positive, got {value[:40]!r}", path, where)
    if not math.isfinite(1.0 / frame_time):  # a denormal such as 1e-320
        raise MotionFormatError(f"frame time {value[:40]!r} is too small", path, where)
    fps = 1.0 / frame_time
    if not MIN_FPS - 0.01 <= fps <= MAX_FPS + 0.01:
        raise MotionFormatError(
            f"frame time {value[:40]} s is a frame rate of {fps:.3g} fps; "
            f"supported: {MIN_FPS:g} to {MAX_FPS:g} fps", path, where)
    return frame_time


def _parse_frames(lines: list[str], start: int, n_frames: int, n_channels: int, path):
    """The frame lines from ``start`` on as ``[n_frames, n_channels]`` finite floats."""
    if n_frames * n_channels > MAX_VALUES:
        raise MotionFormatError(
            f"{n_frames} frames of {n_channels} channels is more than {MAX_VALUES} values",
            path, f"line {start}")
    rows = [i for i in range(start, len(lines)) if lines[i].strip()]
    values = None
    if len(rows) == n_frames:
        values = _read_floats([lines[i] for i in rows], n_channels)
    if values is None:
        _raise_bad_frames(lines, rows, n_frames, n_channels, path)
    if not np.isfinite(values).all():
        row, col = np.argwhere(~np.isfinite(values))[0]
        raise MotionFormatError(
            f"value {values[row, col]} in channel {col + 1} is not finite",
            path,
            f"line {rows[row] + 1}",
        )
    if values.size and np.abs(values).max() > MAX_ABS_VALUE:
        row, col = np.argwhere(np.abs(values) > MAX_ABS_VALUE)[0]
        raise MotionFormatError(
            f"value {values[row, col]:g} in channel {col + 1} is out of range "
            f"(at most {MAX_ABS_VALUE:g} cm or degrees)", path, f"line {rows[row] + 1}")
    return values


def _read_floats(body: list[str], n_channels: int) -> np.ndarray | None:
    """Frame lines as a ``[T, n_channels]`` array, or None when they do not parse as that."""
    if not body:
        return np.zeros((0, n_channels))
    try:
        # numpy's C reader is several times faster than str.split + float on large clips.
        values = np.loadtxt(body, dtype=np.float64, comments=None, ndmin=2)
    except ValueError:
        values = _read_floats_python(body, n_channels)
    if values is None or values.shape != (len(body), n_channels):
        return None
    return values


def _read_floats_python(body: list[str], n_channels: int) -> np.ndarray | None:
    """Fallback for what Python's float() reads but numpy's reader rejects (e.g. ``1_0``)."""
    rows = [line.split() for line in body]
    if any(len(r) != n_channels for r in rows):
        return None
    try:
        return np.array([[float(v) for v in r] for r in rows], dtype=np.float64)
    except ValueError:
        return None


def _raise_bad_frames(lines: list[str], rows: list[int], n_frames: int, n_channels: int, path):
    """Slow path, only taken for a broken file: name the first bad frame line."""
    for i in rows[:n_frames]:
        tok = lines[i].split()
        where = f"line {i + 1}"
        if len(tok) != n_channels:
            cut = len(tok) < n_channels and i == rows[-1]
            raise MotionFormatError(
                f"frame has {len(tok)} values, the hierarchy declares {n_channels} channels"
                + (" (file truncated?)" if cut else ""),
                path,
                where,
            )
        for v in tok:
            try:
                float(v)
            except ValueError:
                raise MotionFormatError(f"{v[:20]!r} is not a number", path, where) from None
    if len(rows) < n_frames:
        raise MotionFormatError(
            f"header says {n_frames} frames but the file has only {len(rows)} frame lines"
            " (truncated?)",
            path,
            f"line {len(lines)}",
        )
    if len(rows) > n_frames:
        raise MotionFormatError(
            f"header says {n_frames} frames but there are more frame lines",
            path,
            f"line {rows[n_frames] + 1}",
        )
    raise MotionFormatError("malformed frame data", path, f"line {rows[0] + 1}")


# -- channels <-> Motion -------------------------------------------------------------------
def _motion_from_channels(skeleton: Skeleton, values: np.ndarray, fps: float, path) -> Motion:
    t, j = values.shape[0], len(skeleton)
    rotations = np.zeros((t, j, 4))
    rotations[..., 3] = 1.0
    translations = np.broadcast_to(skeleton.offsets, (t, j, 3)).copy()
    animated_translation = False
    col = 0
    by_order: dict[str, list[tuple[int, list[int]]]] = {}
    for k, chans in enumerate(skeleton.channels):
        rot_cols = []
        for c in chans:
            if c in POSITION_CHANNELS:
                translations[:, k, POSITION_CHANNELS.index(c)] = values[:, col]
                animated_translation |= k > 0
            else:
                rot_cols.append(col)
            col += 1
        if rot_cols:
            by_order.setdefault(skeleton.rotation_order(k), []).append((k, rot_cols))
    # One vectorised conversion per Euler order (usually a single order for the file).
    for order, items in by_order.items():
        joints = [k for k, _ in items]
        cols = np.array([c for _, c in items])
        rotations[:, joints] = euler_to_quat(values[:, cols], order)
    local = translations if animated_translation else None
    return Motion(skeleton, fps, translations[:, 0].copy(), rotations, local)


def motion_to_channels(motion: Motion, scale: float = 1.0) -> np.ndarray:
    """The BVH channel values ``[T, C]`` of a motion, in the skeleton's channel layout.

    Positions are multiplied by ``scale`` (file units per centimetre).
    """
    skel = motion.skeleton
    trans = motion.joint_translations() * scale
    out = np.zeros((motion.num_frames, skel.num_channels))
    col = 0
    for k, chans in enumerate(skel.channels):
        order = skel.rotation_order(k)
        euler = quat_to_euler(motion.rotations[:, k], order) if order else None
        r = 0
        for c in chans:
            if c in POSITION_CHANNELS:
                out[:, col] = trans[:, k, POSITION_CHANNELS.index(c)]
            else:
                out[:, col] = euler[:, r]
                r += 1
            col += 1
    return out


def format_bvh(motion: Motion, precision: int = 6, units: str = "cm") -> str:
    """BVH text of ``motion``; lengths in ``units`` (``cm`` or ``m``)."""
    return "".join(bvh_pieces(motion, precision, units))


def bvh_pieces(motion: Motion, precision: int = 6, units: str = "cm",
               frames_per_piece: int = FRAMES_PER_PIECE) -> Iterator[str]:
    """The BVH text of ``motion`` in pieces: the hierarchy and header, then the frames
    ``frames_per_piece`` at a time, so that a long motion is never one string in memory."""
    skel = motion.skeleton
    scale = _unit_scale(units)
    header, written = _hierarchy_lines(skel, scale, precision)
    header += ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {1.0 / motion.fps:.8f}"]
    yield "\n".join(header) + "\n"
    row_fmt = " ".join([f"%.{precision}f"] * skel.num_channels)
    for start in range(0, motion.num_frames, frames_per_piece):
        piece = motion.slice(start, min(motion.num_frames, start + frames_per_piece))
        values = _columns_in_joint_order(motion_to_channels(piece, scale), skel, written)
        rows = [row_fmt % tuple(row) for row in values.tolist()]  # Python floats format faster
        yield "\n".join(rows) + "\n"


def _hierarchy_lines(skel: Skeleton, scale: float, precision: int) -> tuple[list[str], list[int]]:
    """The HIERARCHY section's lines, and the joints in the order it lists them."""
    offsets = skel.offsets * scale
    if skel.has_position(0):
        offsets[0] = 0.0  # the root's channels carry its absolute position
    children: dict[int, list[int]] = {k: [] for k in range(len(skel))}
    for k in range(1, len(skel)):
        children[int(skel.parents[k])].append(k)
    out = ["HIERARCHY"]
    written: list[int] = []  # joints in the order the hierarchy lists them

    def fmt(v) -> str:
        return " ".join(f"{x:.{precision}f}" for x in v)

    def joint_lines(k: int, depth: int) -> list[str]:
        pad = "  " * depth
        chans = skel.channels[k]
        return [f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {skel.names[k]}", pad + "{",
                f"{pad}  OFFSET {fmt(offsets[k])}",
                f"{pad}  CHANNELS {len(chans)}" + "".join(" " + c for c in chans)]

    def closing_lines(k: int, depth: int) -> list[str]:
        pad = "  " * depth
        end = []
        if k in skel.end_sites:
            end = [f"{pad}  End Site", pad + "  {",
                   f"{pad}    OFFSET {fmt(skel.end_sites[k] * scale)}", pad + "  }"]
        return [*end, pad + "}"]

    # Depth-first with an explicit stack: a deep chain must not exhaust Python's recursion.
    stack: list[tuple[int, int, bool]] = [(0, 0, False)]  # (joint, depth, children done)
    while stack:
        k, depth, done = stack.pop()
        if done:
            out.extend(closing_lines(k, depth))
            continue
        written.append(k)
        out.extend(joint_lines(k, depth))
        stack.append((k, depth, True))
        stack.extend((c, depth + 1, False) for c in reversed(children[k]))
    return out, written


def _columns_in_joint_order(values: np.ndarray, skel: Skeleton, order: list[int]) -> np.ndarray:
    """Channel columns regrouped for joints listed in ``order``.

    The hierarchy is written depth-first, which differs from the skeleton's own order
    when that order is topological but not depth-first (SMPL-X, retargeted skeletons);
    the frame values must follow the written order or they land on the wrong joints.
    """
    starts = np.cumsum([0] + [len(c) for c in skel.channels])
    cols = [np.arange(starts[k], starts[k + 1]) for k in order]
    return values[:, np.concatenate(cols).astype(np.int64)]


def _unit_scale(units: str) -> float:
    if units not in UNIT_SCALE:
        raise MotionFormatError(f"units must be one of {', '.join(UNIT_SCALE)}, got {units!r}")
    return UNIT_SCALE[units]


def save_bvh(motion: Motion, path: str | Path, precision: int = 6, units: str = "cm") -> None:
    """Write ``motion`` as BVH (UTF-8, LF line ends), atomically: complete or absent.

    ``units`` is ``cm`` (our motion's own unit) or ``m`` (for tools that assume metres).
    """
    _unit_scale(units)
    skel = motion.skeleton
    if any(skel.rotation_order(k) and len(skel.rotation_order(k)) != 3 for k in range(len(skel))):
        raise MotionFormatError("every rotated joint needs three rotation channels to save", path)
    if not _all_finite(motion):
        raise MotionFormatError("motion has NaN or inf values, refusing to write", path)
    with atomic_path(path) as tmp, tmp.open("w", encoding="utf-8", newline="\n") as out:
        # UTF-8, as load_bvh reads: joint names need not be ASCII. Streamed piece by piece.
        out.writelines(bvh_pieces(motion, precision, units))


def _all_finite(motion: Motion) -> bool:
    """Every number that :func:`format_bvh` writes is finite (a NaN would write ``nan``)."""
    skel = motion.skeleton
    arrays = [motion.rotations, motion.root_translation, skel.offsets, *skel.end_sites.values()]
    if motion.local_translations is not None:
        arrays.append(motion.local_translations)
    return math.isfinite(motion.fps) and all(np.isfinite(a).all() for a in arrays)
