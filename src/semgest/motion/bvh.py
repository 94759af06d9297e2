"""BVH reading and writing.

Accepts any channel order per joint, 3 or 6 channels (any subset of the six), End Sites,
CRLF or LF line ends and scientific notation. Position channels replace the joint's
rest offset (what exporters such as MotionBuilder write). Every problem is reported as a
:class:`~semgest.errors.MotionFormatError` naming the file and line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from semgest.errors import MotionFormatError
from semgest.io_utils import atomic_path
from semgest.motion.motion import Motion
from semgest.motion.rotations import euler_to_quat, quat_to_euler
from semgest.motion.skeleton import POSITION_CHANNELS, ROTATION_CHANNELS, Skeleton

_KNOWN_CHANNELS = set(POSITION_CHANNELS) | set(ROTATION_CHANNELS)


def load_bvh(path: str | Path) -> Motion:
    """Read a BVH file into a :class:`Motion` (rotations as quaternions)."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise MotionFormatError("file not found", path) from None
    except IsADirectoryError:
        raise MotionFormatError("is a directory, expected a BVH file", path) from None
    except UnicodeDecodeError as exc:
        raise MotionFormatError(f"not a text file (byte {exc.start} is not UTF-8)", path) from None
    return parse_bvh(text, path)


def parse_bvh(text: str, path: str | Path = "<bvh>") -> Motion:
    lines = text.splitlines()
    skeleton, motion_line = _parse_hierarchy(lines, path)
    n_frames, frame_time, data_line = _parse_motion_header(lines, motion_line, path)
    values = _parse_frames(lines, data_line, n_frames, skeleton.num_channels, path)
    return _motion_from_channels(skeleton, values, _frame_rate(frame_time), path)


def _frame_rate(frame_time: float) -> float:
    """1 / frame time, snapped to a whole rate when the file rounded it (0.016667 -> 60)."""
    fps = 1.0 / frame_time
    return float(round(fps)) if abs(fps - round(fps)) < 0.01 else fps


# -- hierarchy ------------------------------------------------------------------------------
def _parse_hierarchy(lines: list[str], path) -> tuple[Skeleton, int]:
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    end_sites: dict[int, np.ndarray] = {}
    stack: list[int] = []  # open joints; -2 marks an End Site block
    pending: int | None = None  # joint (or -2) whose "{" is expected next
    seen_root = False

    def fail(i: int, msg: str):
        raise MotionFormatError(msg, path, f"line {i + 1}")

    for i, line in enumerate(lines):
        tok = line.split()
        if not tok:
            continue
        key = tok[0]
        if key == "HIERARCHY":
            continue
        if key == "MOTION":
            if stack or pending is not None:
                fail(i, "MOTION before the hierarchy was closed (missing '}')")
            if not names:
                fail(i, "no ROOT joint before MOTION")
            return Skeleton(names, parents, offsets, channels, end_sites), i
        if key in ("ROOT", "JOINT"):
            if len(tok) < 2:
                fail(i, f"{key} without a joint name")
            if key == "ROOT" and (seen_root or stack):
                fail(i, "a second ROOT (only one skeleton per file is supported)")
            if key == "JOINT" and not stack:
                fail(i, "JOINT outside of any ROOT")
            if stack and stack[-1] == -2:
                fail(i, "JOINT inside an End Site")
            seen_root = True
            name = " ".join(tok[1:])
            if name in names:
                fail(i, f"duplicate joint name {name!r}")
            names.append(name)
            parents.append(stack[-1] if stack else -1)
            offsets.append([0.0, 0.0, 0.0])
            channels.append(())
            pending = len(names) - 1
        elif key == "End":
            if not stack or stack[-1] == -2:
                fail(i, "End Site outside of a joint")
            pending = -2
        elif key == "{":
            if pending is None:
                fail(i, "'{' without a ROOT, JOINT or End Site before it")
            stack.append(pending)
            pending = None
        elif key == "}":
            if not stack:
                fail(i, "unbalanced '}'")
            stack.pop()
        elif key == "OFFSET":
            if not stack:
                fail(i, "OFFSET outside of a joint")
            try:
                off = [float(v) for v in tok[1:4]]
            except ValueError:
                fail(i, f"OFFSET values are not numbers: {' '.join(tok[1:4])!r}")
            if len(off) != 3 or not np.all(np.isfinite(off)):
                fail(i, "OFFSET needs three finite numbers")
            if stack[-1] == -2:
                end_sites[stack[-2]] = np.array(off)
            else:
                offsets[stack[-1]] = off
        elif key == "CHANNELS":
            if not stack or stack[-1] == -2:
                fail(i, "CHANNELS outside of a joint")
            try:
                count = int(tok[1])
            except (IndexError, ValueError):
                fail(i, "CHANNELS needs a count")
            chans = tuple(tok[2:])
            if len(chans) != count:
                fail(i, f"CHANNELS says {count} but lists {len(chans)}")
            unknown = [c for c in chans if c not in _KNOWN_CHANNELS]
            if unknown:
                fail(i, f"unknown channel {unknown[0]!r}")
            if len(set(chans)) != len(chans):
                fail(i, "a channel is listed twice")
            channels[stack[-1]] = chans
        else:
            fail(i, f"unexpected {key!r} in the hierarchy")
    raise MotionFormatError("no MOTION section (file truncated?)", path)


def _parse_motion_header(lines: list[str], start: int, path) -> tuple[int, float, int]:
    header: dict[str, str] = {}
    i = start + 1
    while i < len(lines) and len(header) < 2:
        line = lines[i].strip()
        i += 1
        if not line:
            continue
        key, _, value = line.partition(":")
        key = key.strip().lower()
        if key not in ("frames", "frame time"):
            raise MotionFormatError(
                f"expected 'Frames:' and 'Frame Time:' after MOTION, got {line[:40]!r}",
                path,
                f"line {i}",
            )
        header[key] = value.strip()
    if len(header) < 2:
        raise MotionFormatError("MOTION section lacks 'Frames:' or 'Frame Time:'", path)
    try:
        n_frames = int(header["frames"])
        frame_time = float(header["frame time"])
    except ValueError:
        raise MotionFormatError("'Frames:' or 'Frame Time:' is not a number", path) from None
    if n_frames < 0:
        raise MotionFormatError(f"negative frame count {n_frames}", path)
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise MotionFormatError(f"frame time must be positive, got {frame_time}", path)
    return n_frames, frame_time, i


def _parse_frames(lines: list[str], start: int, n_frames: int, n_channels: int, path):
    body = [line for line in lines[start:] if line.strip()]
    if len(body) != n_frames:
        raise MotionFormatError(
            f"header says {n_frames} frames but the file has {len(body)} frame lines"
            + (" (truncated?)" if len(body) < n_frames else ""),
            path,
            f"line {start + 1 + min(len(body), n_frames)}",
        )
    try:
        values = np.array(" ".join(body).split(), dtype=np.float64)
    except ValueError:
        _raise_bad_line(body, start, n_channels, path)
    if values.size != n_frames * n_channels:
        _raise_bad_line(body, start, n_channels, path)
    values = values.reshape(n_frames, n_channels)
    if not np.all(np.isfinite(values)):
        row, col = np.argwhere(~np.isfinite(values))[0]
        raise MotionFormatError(
            f"value {values[row, col]} in channel {col + 1} is not finite",
            path,
            f"line {start + 1 + row}",
        )
    return values


def _raise_bad_line(body: list[str], start: int, n_channels: int, path):
    """Slow path, only taken for a broken file: find and name the first bad frame line."""
    for k, line in enumerate(body):
        tok = line.split()
        where = f"line {start + 1 + k}"
        if len(tok) != n_channels:
            raise MotionFormatError(
                f"frame has {len(tok)} values, the hierarchy declares {n_channels} channels",
                path,
                where,
            )
        for v in tok:
            try:
                float(v)
            except ValueError:
                raise MotionFormatError(f"{v[:20]!r} is not a number", path, where) from None
    raise MotionFormatError("malformed frame data", path)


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


def motion_to_channels(motion: Motion) -> np.ndarray:
    """The BVH channel values ``[T, C]`` of a motion, in the skeleton's channel layout."""
    skel = motion.skeleton
    trans = motion.joint_translations()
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


def format_bvh(motion: Motion, precision: int = 6) -> str:
    skel = motion.skeleton
    children: dict[int, list[int]] = {k: [] for k in range(len(skel))}
    for k in range(1, len(skel)):
        children[int(skel.parents[k])].append(k)
    out = ["HIERARCHY"]

    def fmt(v) -> str:
        return " ".join(f"{x:.{precision}f}" for x in v)

    def emit(k: int, depth: int) -> None:
        pad = "  " * depth
        out.append(f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {skel.names[k]}")
        out.append(pad + "{")
        out.append(f"{pad}  OFFSET {fmt(skel.offsets[k])}")
        chans = skel.channels[k]
        out.append(f"{pad}  CHANNELS {len(chans)}" + "".join(" " + c for c in chans))
        for c in children[k]:
            emit(c, depth + 1)
        if k in skel.end_sites:
            out.extend(
                [
                    f"{pad}  End Site",
                    pad + "  {",
                    f"{pad}    OFFSET {fmt(skel.end_sites[k])}",
                    pad + "  }",
                ]
            )
        out.append(pad + "}")

    emit(0, 0)
    out += ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {1.0 / motion.fps:.8f}"]
    values = motion_to_channels(motion)
    row_fmt = " ".join([f"%.{precision}f"] * values.shape[1])
    out += [row_fmt % tuple(row) for row in values]
    return "\n".join(out) + "\n"


def save_bvh(motion: Motion, path: str | Path, precision: int = 6) -> None:
    """Write ``motion`` as BVH (LF line ends), atomically: the file appears complete or not."""
    skel = motion.skeleton
    if any(skel.rotation_order(k) and len(skel.rotation_order(k)) != 3 for k in range(len(skel))):
        raise MotionFormatError("every rotated joint needs three rotation channels to save", path)
    if not (np.all(np.isfinite(motion.rotations)) and np.all(np.isfinite(motion.root_translation))):
        raise MotionFormatError("motion has NaN or inf values, refusing to write", path)
    text = format_bvh(motion, precision)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="ascii", newline="\n")
