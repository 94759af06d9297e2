"""What ``semgest library list|show|render|build`` do, as plain functions returning text/paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from semgest.errors import SemgestError, printable
from semgest.io_utils import staged_folder
from semgest.library.authoring import phase_seconds
from semgest.library.inventory import Clip, save_inventory
from semgest.library.library import Library, load_library
from semgest.library.preview import gesture_strip, save_sheet
from semgest.motion.bvh import save_bvh


def list_text(library: Library) -> str:
    """One line per gesture: identifier, label, hands, number of clips."""
    width = max((len(g.id) for g in library), default=2)
    lines = [f"{g.id:<{width}}  {printable(g.label)}  ({g.hands}, {len(g.clips)} clips)"
             for g in library]
    return "\n".join([*lines, f"{len(library)} gestures"])


def show_text(library: Library, gesture_id: str) -> str:
    """Everything the inventory says about one gesture, plus each clip's stroke."""
    g = library.get(gesture_id)
    lines = [f"{g.id}: {g.label}", f"  category: {g.category or '-'}   hands: {g.hands}",
             f"  description: {g.description}", f"  meaning: {g.meaning}", "  examples:"]
    lines += [f"    - {s}" for s in g.examples]
    lines.append(f"  source: {g.source}")
    for key in ("official_id", "semantic_id"):
        if getattr(g, key) is not None:
            lines.append(f"  {key}: {getattr(g, key)}")
    lines.append("  clips:")
    for k, clip in enumerate(g.clips):
        lines.append(f"    [{k}] {_clip_line(library, g.id, k, clip)}")
    return "\n".join(printable(line) for line in lines)


def _clip_line(library: Library, gesture_id: str, index: int, clip: Clip) -> str:
    source = clip.bvh if clip.bvh is not None else clip.authored
    varied = [f"{k}={v}" for k, v in (("mirror", clip.mirror), ("tempo", clip.tempo),
                                      ("amplitude", clip.amplitude))
              if v not in (False, 1.0)]
    stroke = library.stroke(gesture_id, index)
    stroke_text = "stroke not detected yet" if stroke is None else \
        f"stroke {stroke[0]:.2f}-{stroke[1]:.2f} s"
    name = clip.name or str(index)
    return f"{name}: {source} {' '.join(varied)} ({library.hands(gesture_id, index)} hand, " \
           f"{stroke_text})".replace("  ", " ")


def key_frames(library: Library, gesture_id: str, variant: int | str, num_frames: int,
               fps: float) -> tuple[list[int], list[str]]:
    """Frames that show a clip's phases: preparation end, stroke middle and end, hold end."""
    clip = library.clip(gesture_id, variant)
    if clip.authored is not None:
        phases = phase_seconds(library.authored_clip(clip), library.variation(clip))
        times = {"prep end": phases["preparation"][1],
                 "stroke mid": float(np.mean(phases["stroke"])),
                 "stroke end": phases["stroke"][1], "hold end": phases["hold"][1] - 0.03}
    else:
        stroke = library.stroke(gesture_id, variant)
        start, end = stroke if stroke is not None else (0.0, num_frames / fps)
        times = {"start": start, "1/3": start + (end - start) / 3,
                 "2/3": start + 2 * (end - start) / 3, "end": end}
    frames = [int(np.clip(round(t * fps), 0, num_frames - 1)) for t in times.values()]
    return frames, list(times)


def render_gesture(library: Library, gesture_id: str, path: str | Path,
                   variants: list[int | str] | None = None, tile: int = 240) -> Path:
    """A contact sheet of a gesture: one row per clip at its key frames, each frame shown
    as the body (3/4 view) beside close-ups of the hands that carry it."""
    gesture = library.get(gesture_id)
    variants = list(range(len(gesture.clips))) if variants is None else variants
    rows = [gesture_row(library, gesture.id, v, tile) for v in variants]
    return save_sheet(rows, path)


def gesture_row(library: Library, gesture_id: str, variant: int | str, tile: int = 240):
    """One clip's strip of key frames (a PIL image)."""
    motion = library.motion(gesture_id, variant)
    frames, names = key_frames(library, gesture_id, variant, motion.num_frames, motion.fps)
    hands = library.hands(gesture_id, variant)
    hands = ["left", "right"] if hands == "both" else [hands]
    clip = library.clip(gesture_id, variant)
    label = f"{gesture_id} [{clip.name or variant}]"
    return gesture_strip(motion, frames, [f"{label} {n}" for n in names], hands, tile=tile)


def render_library(library: Library, folder: str | Path, per_sheet: int = 4,
                   variant: int | str = 0, tile: int = 200) -> list[Path]:
    """Contact sheets of every gesture (``per_sheet`` gestures each) into ``folder``."""
    folder = Path(folder)
    paths = []
    ids = library.ids
    for start in range(0, len(ids), per_sheet):
        chunk = ids[start:start + per_sheet]
        rows = [gesture_row(library, gid, variant, tile) for gid in chunk]
        paths.append(save_sheet(rows, folder / f"library_{start // per_sheet + 1:02d}.png"))
    return paths


def build_library(source: str | Path, out_dir: str | Path) -> Path:
    """Solve every authored clip of a library to BVH files in ``out_dir`` and write an
    inventory there that names them, with their strokes; BVH clips are referenced where
    they are. Returns the new inventory's path."""
    library = load_library(source)
    out = Path(out_dir).resolve()
    if out == library.folder.resolve():
        raise SemgestError("the output folder must differ from the source library", out)
    if out.is_dir() and any(out.iterdir()) and not (out / "inventory.yaml").is_file():
        raise SemgestError("the folder exists and is not a library: give a new folder (it is "
                           "replaced whole)", out)
    inventory = library.inventory.model_copy(deep=True)
    # Built in a staging folder that replaces ``out`` whole at the end: an interrupt or a
    # failure leaves the previous library as it was.
    with staged_folder(out) as staging:
        (staging / "clips").mkdir()
        for gesture in inventory.gestures:
            for k, clip in enumerate(gesture.clips):
                gesture.clips[k] = _built_clip(library, gesture.id, k, clip, staging,
                                               save_bvh)
        save_inventory(inventory, staging / "inventory.yaml")
    return out / "inventory.yaml"


def _built_clip(library: Library, gesture_id: str, index: int, clip: Clip, out: Path,
                save_bvh) -> Clip:
    stroke = library.stroke(gesture_id, index)
    hands = library.hands(gesture_id, index)
    if clip.bvh is not None:
        path = library.clip_path(clip).resolve()
        return clip.model_copy(update={"bvh": str(path), "stroke": stroke, "hands": hands})
    name = f"{gesture_id}-{clip.name or index}.bvh"
    save_bvh(library.motion(gesture_id, index), out / "clips" / name)
    return Clip(name=clip.name, bvh=f"clips/{name}", stroke=stroke, hands=hands)
