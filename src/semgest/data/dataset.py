"""Opening a dataset by spec (``"seg:../shared/data/seg"``) and loading its clips lazily."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

from tqdm import tqdm

from semgest.audio.transcript import read_transcript
from semgest.data.clip import Clip
from semgest.data.readers import READERS, ClipSource
from semgest.errors import SemgestError
from semgest.motion.files import load_motion
from semgest.motion.retarget import to_default
from semgest.motion.skeletons import detect_skeleton

_PROGRESS_FROM = 20  # clips; fewer load quickly enough not to need a bar


class Dataset:
    """The clips of one dataset folder, loaded one at a time when iterated.

    Iterating again reads the files again; ``len()`` is the number of clips found.
    With ``retarget_to_default`` every clip's motion is converted to the default skeleton
    and ``meta["source_skeleton"]`` names the skeleton it came from.
    """

    def __init__(
        self,
        reader: str,
        root: Path,
        sources: list[ClipSource],
        retarget_to_default: bool = False,
        progress: bool | None = None,
    ):
        self.reader = reader
        self.root = root
        self.sources = sources
        self.retarget_to_default = retarget_to_default
        self.progress = progress

    def __len__(self) -> int:
        return len(self.sources)

    def __iter__(self) -> Iterator[Clip]:
        show = self.progress
        if show is None:
            show = len(self.sources) >= _PROGRESS_FROM and sys.stderr.isatty()
        bar = tqdm(self.sources, desc=f"loading {self.reader}", unit="clip", disable=not show)
        for source in bar:
            yield self.load(source)

    def load(self, source: ClipSource) -> Clip:
        motion = load_motion(source.motion)
        meta = dict(source.meta)
        if self.retarget_to_default:
            meta["source_skeleton"] = detect_skeleton(motion.skeleton)
            motion = to_default(motion)
        words = read_transcript(source.words) if source.words is not None else None
        return Clip(motion, source.audio, words, meta)

    def __repr__(self) -> str:
        return f"Dataset({self.reader}:{self.root}, {len(self)} clips)"


def open_dataset(
    spec: str, retarget_to_default: bool = False, progress: bool | None = None
) -> Dataset:
    """``"READER:FOLDER"``, e.g. ``"seg:../shared/data/seg"``, as an iterable of clips;
    several specs joined by ``+`` read as one dataset.

    Readers: ``seg``, ``beat``, ``beat2``, ``zeggs``, ``bandai``, ``folder``, ``synthetic``.
    Raises a :class:`SemgestError` for an unknown reader, a missing folder, or a folder
    without any clip. ``progress`` shows a progress bar (default: for many clips on a terminal).
    """
    if "+" in spec:  # several datasets as one, e.g. folder:lib/clips+synthetic:runs/syn
        parts = [open_dataset(s, retarget_to_default, progress) for s in spec.split("+")]
        sources = [src for d in parts for src in d.sources]
        return Dataset("+".join(d.reader for d in parts), parts[0].root, sources,
                       retarget_to_default, progress)
    reader, sep, folder = spec.partition(":")
    if not sep or not folder:
        raise SemgestError(f"dataset spec {spec!r} is not READER:FOLDER (e.g. seg:data/seg)")
    if reader not in READERS:
        raise SemgestError(
            f"unknown dataset reader {reader!r}; known readers: {', '.join(READERS)}"
        )
    root = Path(folder)
    if not root.exists():
        raise SemgestError("dataset folder not found", root)
    if not root.is_dir():
        raise SemgestError("is not a folder", root)
    find, pattern = READERS[reader]
    sources = find(root)
    if not sources:
        raise SemgestError(f"no {pattern} motion files for the {reader!r} reader", root)
    return Dataset(reader, root, sources, retarget_to_default, progress)
