"""A loaded gesture library: the inventory plus access to each clip's motion and stroke."""

from __future__ import annotations

import difflib
import os
from collections.abc import Sequence
from pathlib import Path

from pydantic import ValidationError

from semgest.errors import SemgestError, printable
from semgest.io_utils import resolve_inside
from semgest.library.authoring import AuthoredClip, Variation, solve_clip, stroke_seconds
from semgest.library.inventory import (
    Clip,
    Gesture,
    Inventory,
    LibraryError,
    duplicate_problems,
    inventory_file,
    parse_inventory,
    read_document,
)
from semgest.motion.bvh import load_bvh
from semgest.motion.motion import Motion
from semgest.motion.skeleton import Skeleton
from semgest.motion.skeletons import default_skeleton

DEFAULT_LIBRARY = Path(__file__).parent / "default"
# Folders outside a library that its clips may still name by absolute path (an imported
# SeG copy kept where it is), separated by os.pathsep. Nothing else outside is read.
TRUSTED_ROOTS_ENV = "SEMGEST_LIBRARY_ROOTS"


def trusted_roots() -> list[Path]:
    return [Path(p) for p in os.environ.get(TRUSTED_ROOTS_ENV, "").split(os.pathsep) if p]


def default_library_path() -> Path:
    return DEFAULT_LIBRARY


def is_default_library(library) -> bool:
    """Whether ``library`` (None, a folder, its inventory file, or a loaded Library) is the
    shipped one."""
    if library is None:
        return True
    try:
        folder = Path(getattr(library, "folder", library))
    except TypeError:
        return False
    if folder.suffix in (".yaml", ".yml", ".json"):  # the inventory file itself
        folder = folder.parent
    return folder.resolve() == DEFAULT_LIBRARY.resolve()


class Library:
    """Gestures by identifier, their clips as Motion, and each clip's stroke (seconds)."""

    def __init__(self, inventory: Inventory, folder: Path, path: Path | None = None,
                 roots: Sequence[Path] = ()):
        self.inventory = inventory
        self.folder = Path(folder)
        self.path = path
        self.roots = [Path(r) for r in roots] + trusted_roots()
        self._by_id = {g.id: g for g in inventory.gestures}
        self._authored: dict[str, dict[str, AuthoredClip]] = {}
        self._motions: dict[tuple[str, int], Motion] = {}

    # -- lookup ---------------------------------------------------------------------------
    @property
    def gestures(self) -> list[Gesture]:
        return list(self.inventory.gestures)

    @property
    def ids(self) -> list[str]:
        return [g.id for g in self.inventory.gestures]

    def __len__(self) -> int:
        return len(self.inventory.gestures)

    def __iter__(self):
        return iter(self.inventory.gestures)

    def __contains__(self, gesture_id: str) -> bool:
        return gesture_id in self._by_id

    def get(self, gesture_id: str) -> Gesture:
        """A gesture by identifier or (case-insensitive) label."""
        if gesture_id in self._by_id:
            return self._by_id[gesture_id]
        by_label = {g.label.upper(): g for g in self.inventory.gestures}
        if gesture_id.upper() in by_label:
            return by_label[gesture_id.upper()]
        close = difflib.get_close_matches(gesture_id, self.ids, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise SemgestError(f"no gesture {gesture_id!r} in the library{hint}", self.path)

    def clip(self, gesture_id: str, variant: int | str = 0) -> Clip:
        """A gesture's clip by position or name."""
        gesture = self.get(gesture_id)
        names = gesture.clip_names()
        if isinstance(variant, str) and variant in names:
            return gesture.clips[names.index(variant)]
        if isinstance(variant, int) and -len(names) <= variant < len(names):
            return gesture.clips[variant]
        raise SemgestError(f"gesture {gesture.id!r} has no clip {variant!r} "
                           f"(clips: {', '.join(names)})", self.path)

    def variant_index(self, gesture_id: str, variant: int | str) -> int:
        gesture = self.get(gesture_id)
        return gesture.clips.index(self.clip(gesture_id, variant))

    # -- clips ----------------------------------------------------------------------------
    def clip_path(self, clip: Clip) -> Path:
        """Where a BVH clip or an authored keyframe file is (relative to the folder)."""
        name = clip.bvh if clip.bvh is not None else clip.authored.split("#")[0]
        return self._resolve(name)

    def authored_clip(self, clip: Clip) -> AuthoredClip:
        file, _, name = clip.authored.partition("#")
        clips = self._authored_file(file)
        if not name and len(clips) == 1:
            return next(iter(clips.values()))
        if name not in clips:
            raise SemgestError(f"no authored clip {name!r} in {file}", self.folder / file)
        return clips[name]

    def _authored_file(self, file: str) -> dict[str, AuthoredClip]:
        if file not in self._authored:
            self._authored[file] = read_authored_file(self._resolve(file))
        return self._authored[file]

    def _resolve(self, file: str) -> Path:
        """``file`` inside the library folder (or a trusted root, for an absolute path);
        anything that resolves elsewhere, through ``..`` or a symlink, is refused."""
        if Path(file).is_absolute():
            for root in self.roots:
                try:
                    return resolve_inside(root, file, "clip file")
                except SemgestError:
                    continue
            raise SemgestError(
                f"clip file {printable(file[:80])!r} is outside the library folder and every "
                f"trusted root; if you trust this library (your own import-seg of a SeG copy), "
                f"list that copy's folder in {TRUSTED_ROOTS_ENV}", self.folder)
        return resolve_inside(self.folder, file, "clip file")

    def variation(self, clip: Clip) -> Variation:
        return Variation(mirror=clip.mirror, tempo=clip.tempo, amplitude=clip.amplitude)

    def motion(self, gesture_id: str, variant: int | str = 0,
               skeleton: Skeleton | None = None) -> Motion:
        """The clip as a Motion: a BVH read as is, or authored keys solved on ``skeleton``."""
        gesture = self.get(gesture_id)
        index = self.variant_index(gesture.id, variant)
        clip = gesture.clips[index]
        if clip.bvh is not None:
            return load_bvh(self.clip_path(clip))
        key = (gesture.id, index)
        if skeleton is not None:
            return solve_clip(self.authored_clip(clip), skeleton, self.inventory.fps,
                              self.variation(clip), seed=f"{gesture.id}/{index}")
        if key not in self._motions:
            self._motions[key] = solve_clip(self.authored_clip(clip), default_skeleton(),
                                            self.inventory.fps, self.variation(clip),
                                            seed=f"{gesture.id}/{index}")
        return self._motions[key].copy()

    def stroke(self, gesture_id: str, variant: int | str = 0) -> tuple[float, float] | None:
        """The clip's stroke (start, end) in seconds: given, from authored phases, or None."""
        clip = self.clip(gesture_id, variant)
        if clip.stroke is not None:
            return tuple(clip.stroke)
        if clip.authored is not None:
            return stroke_seconds(self.authored_clip(clip), self.variation(clip))
        return None  # a captured clip whose stroke has not been detected yet

    def hands(self, gesture_id: str, variant: int | str = 0) -> str:
        """Which hands carry this clip: its own field, else the authored keys, else the
        gesture's field."""
        clip = self.clip(gesture_id, variant)
        if clip.hands is not None:
            return clip.hands
        if clip.authored is not None:
            hands = self.authored_clip(clip).hands
            if clip.mirror and hands != "both":
                hands = "left" if hands == "right" else "right"
            return hands
        return self.get(gesture_id).hands


# -- loading --------------------------------------------------------------------------------
def read_authored_file(path: Path) -> dict[str, AuthoredClip]:
    """All clips of a keyframe file; schema problems of every clip reported together."""
    if not path.is_file():
        raise SemgestError("authored keyframe file not found", path)
    data = read_document(path)
    if not isinstance(data, dict):
        raise LibraryError(["a keyframe file must map clip names to clips"], path)
    clips, problems = {}, []
    for name, spec in data.items():
        try:
            clips[str(name)] = AuthoredClip.model_validate(spec)
        except ValidationError as exc:
            for err in exc.errors():
                where = ".".join(str(p) for p in err["loc"])
                field = f", field {where}" if where else ""
                problems.append(f"clip {name!r}{field}: "
                                f"{err['msg'].removeprefix('Value error, ')}")
    if problems:
        raise LibraryError(problems, path)
    return clips


def clip_problems(library: Library) -> list[str]:
    """Missing clip files, unknown authored clips and bad keyframes, per gesture and field."""
    problems = []
    for k, gesture in enumerate(library.gestures):
        for c, clip in enumerate(gesture.clips):
            field = f"clips[{c}].{'bvh' if clip.bvh is not None else 'authored'}"
            where = f"gesture {gesture.id!r} (#{k + 1}), field {field}"
            try:
                path = library.clip_path(clip)
            except SemgestError as exc:
                problems.append(f"{where}: {exc.reason}")
                continue
            if not path.is_file():
                problems.append(f"{where}: file not found: {path}")
                continue
            if clip.authored is not None:
                try:
                    library.authored_clip(clip)
                except LibraryError as exc:
                    problems += [f"{where}: {p}" for p in exc.problems]
                except SemgestError as exc:
                    problems.append(f"{where}: {exc.reason}")
    return list(dict.fromkeys(problems))  # a bad shared file is reported once per clip line


def load_library(path: str | Path | None = None, *, check_clips: bool = True,
                 roots: Sequence[Path] = ()) -> Library:
    """Load and validate a library folder or inventory file (None: the shipped default).

    Clip files must lie inside the library's folder, or, named by absolute path, inside
    one of ``roots`` or the folders of ``$SEMGEST_LIBRARY_ROOTS``."""
    file = inventory_file(DEFAULT_LIBRARY if path is None else path)
    data = read_document(file)
    inventory = parse_inventory(data, file)
    library = Library(inventory, file.parent, file, roots)
    problems = duplicate_problems(inventory)
    if check_clips:
        problems += clip_problems(library)
    if problems:
        raise LibraryError(problems, file)
    return library
