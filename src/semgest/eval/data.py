"""Motion for the evaluation encoders: a gesture library and/or datasets, on one skeleton.

A *source spec* is ``library`` (the shipped default library), ``library:PATH`` (any
library folder), or a dataset spec ``READER:FOLDER`` (:func:`semgest.data.open_dataset`);
several are joined with commas, e.g. ``library,seg:../shared/data/seg``. Every motion is
brought to the default skeleton (SeG already has its joint names; BEAT, ZEGGS, SMPL-X are
retargeted), since an encoder is trained for one skeleton.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from semgest.data import open_dataset
from semgest.errors import SemgestError
from semgest.library import load_library
from semgest.motion.motion import Motion
from semgest.motion.retarget import to_default
from semgest.motion.skeletons import default_skeleton


@dataclass
class SourceClip:
    """One clip; ``meta`` has ``source`` (the spec part it came from) and, for library
    clips, ``gesture`` (its id) and ``stroke`` (seconds) when known."""

    name: str
    motion: Motion
    meta: dict[str, Any] = field(default_factory=dict)


def split_specs(spec: str) -> list[str]:
    parts = [p.strip() for p in spec.split(",") if p.strip()]
    if not parts:
        raise SemgestError(f"empty data spec {spec!r}")
    return parts


def on_default_skeleton(motion: Motion) -> Motion:
    if motion.skeleton.names == default_skeleton().names:
        return motion
    return to_default(motion)


def library_clips(path: str | None = None) -> Iterator[SourceClip]:
    library = load_library(path or None)
    tag = f"library:{path}" if path else "library"
    for gesture in library.gestures:
        for k, name in enumerate(gesture.clip_names()):
            motion = on_default_skeleton(library.motion(gesture.id, k))
            meta = {"source": tag, "gesture": gesture.id, "variant": k,
                    "stroke": library.stroke(gesture.id, k)}
            yield SourceClip(f"{gesture.id}/{name}", motion, meta)


def dataset_clips(spec: str, max_clips: int | None = None) -> Iterator[SourceClip]:
    dataset = open_dataset(spec)
    for source in dataset.sources[:max_clips]:
        clip = dataset.load(source)
        meta = {"source": spec, **clip.meta}
        yield SourceClip(f"{dataset.reader}/{clip.name or source.motion.stem}",
                         on_default_skeleton(clip.motion), meta)


def iter_clips(spec: str, max_clips: int | None = None) -> Iterator[SourceClip]:
    """Every clip of every part of ``spec`` (``max_clips`` per part)."""
    for part in split_specs(spec):
        reader, _, path = part.partition(":")
        if reader == "library":
            clips = library_clips(path or None)
            for k, clip in enumerate(clips):
                if max_clips is not None and k >= max_clips:
                    break
                yield clip
        else:
            yield from dataset_clips(part, max_clips)


def resampled(motion: Motion, fps: float) -> Motion:
    return motion if abs(motion.fps - fps) < 1e-6 else motion.resample(fps)


def crop_or_hold(array: np.ndarray, start: int, length: int) -> np.ndarray:
    """``array[start:start+length]`` along axis 0, holding the edge frames outside it."""
    idx = np.clip(np.arange(start, start + length), 0, len(array) - 1)
    return array[idx]


def mirror_motion(motion: Motion) -> Motion:
    """The motion reflected through the body's sagittal (YZ) plane: Left/Right joints
    swapped, local rotations (x, y, z, w) -> (x, -y, -z, w), root x negated. Exact for a
    left/right-symmetric skeleton such as the default one."""
    sk = motion.skeleton
    swap = []
    for name in sk.names:
        other = (name.replace("Left", "\0").replace("Right", "Left").replace("\0", "Right"))
        swap.append(sk.get(other) if sk.get(other) is not None else sk.index(name))
    rot = motion.rotations[:, swap] * np.array([1.0, -1.0, -1.0, 1.0])
    root = motion.root_translation * np.array([-1.0, 1.0, 1.0])
    return Motion(sk, motion.fps, root, rot)
