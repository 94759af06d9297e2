"""Dataset layouts: find each clip's motion, audio and word-timing files, and its metadata.

A reader only looks at file names (and SeG's spreadsheet); motion is loaded later, clip by
clip, by :class:`semgest.data.dataset.Dataset`. Every reader takes the dataset's root
folder and returns :class:`ClipSource` records in a stable (sorted) order.
"""

from __future__ import annotations

import csv
import json
import logging
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from semgest.errors import SemgestError

# Word-timing files looked for beside a motion file, in this order of preference.
WORD_SUFFIXES = (".TextGrid", ".json", ".srt", ".vtt")

log = logging.getLogger("semgest.data")

MOTION_SUFFIXES = (".bvh", ".npz")


@dataclass(frozen=True)
class ClipSource:
    """The files of one clip, before loading."""

    motion: Path
    audio: Path | None = None
    words: Path | None = None
    meta: dict[str, Any] = field(default_factory=dict)


# -- shared helpers --------------------------------------------------------------------------
def _files(root: Path, suffix: str) -> list[Path]:
    """Files under ``root`` (any depth) ending in ``suffix``, case-insensitively, sorted."""
    suffix = suffix.lower()
    return sorted(p for p in root.rglob("*") if p.is_file() and p.name.lower().endswith(suffix))


def _beside(path: Path, suffix: str, folders: tuple[str, ...] = ()) -> Path | None:
    """``stem + suffix`` in the same folder, or in a sibling folder named in ``folders``."""
    places = [path.parent] + [path.parent.parent / f for f in folders]
    for place in places:
        for candidate in (place / (path.stem + suffix), place / (path.stem + suffix.lower())):
            if candidate.is_file():
                return candidate
    return None


def _words_beside(path: Path, folders: tuple[str, ...] = ()) -> Path | None:
    for suffix in WORD_SUFFIXES:
        found = _beside(path, suffix, folders)
        if found is not None:
            return found
    return None


def _base_meta(dataset: str, path: Path) -> dict[str, Any]:
    return {"dataset": dataset, "name": path.stem, "source_file": str(path)}


def _report_missing(dataset: str, sources: list[ClipSource], what: str) -> None:
    missing = [s.motion.stem for s in sources if getattr(s, what) is None]
    if missing:
        log.warning(
            "%s: %d of %d clips have no %s file (e.g. %s)",
            dataset, len(missing), len(sources), what, missing[0],
        )  # fmt: skip


# -- SeG -------------------------------------------------------------------------------------
_SEG_COLUMNS = {
    "semantics-aware index": "index",
    "copyright source": "copyright_source",
    "label": "label",
    "description": "description",
    "contextual meaning": "contextual_meaning",
    "example": "example",
}
_SEG_HEADER_ROW = 3
_SOURCE_TAG = re.compile(r"\s*\[\d+\]\s*$")
_TAKE = re.compile(r"^(?P<label>.*?)(?:-(?P<take>\d+))?$")


def seg_label_key(label: str) -> str:
    """Label or file-name stem to a matching key: letters and digits only, upper case.

    SeG's file names spell labels with ``_`` for spaces and drop or change other marks
    (``FINGERS_'FIVE'`` is ``FINGERS_FIVE``), so only letters and digits are compared.
    """
    return re.sub(r"[^0-9A-Z]", "", _SOURCE_TAG.sub("", label).upper())


def read_seg_inventory(path: str | Path) -> dict[str, dict[str, Any]]:
    """SeG's ``SeG_list.xlsx``: ``{label key: meta}``, header on row 3, data from row 4."""
    import openpyxl

    path = Path(path)
    try:
        book = openpyxl.load_workbook(path, read_only=True, data_only=True)
    except Exception as exc:  # openpyxl raises zip, XML and value errors alike
        raise SemgestError(f"not a readable .xlsx workbook ({exc})", path) from None
    try:
        rows = list(book.active.iter_rows(values_only=True))
    finally:
        book.close()
    columns = _seg_columns(rows, path)
    inventory: dict[str, dict[str, Any]] = {}
    for number, row in enumerate(rows[_SEG_HEADER_ROW:], start=_SEG_HEADER_ROW + 1):
        entry = {key: _cell(row, col) for key, col in columns.items()}
        if entry["label"] is None:
            continue  # blank row
        entry["label"] = _SOURCE_TAG.sub("", entry["label"]).strip()
        entry["index"] = _seg_index(row[columns["index"]], path, number)
        inventory[seg_label_key(entry["label"])] = entry
    if not inventory:
        raise SemgestError(f"no gestures below the header on row {_SEG_HEADER_ROW}", path)
    return inventory


def _seg_columns(rows: list[tuple], path: Path) -> dict[str, int]:
    if len(rows) < _SEG_HEADER_ROW:
        raise SemgestError(f"the sheet ends before its header row {_SEG_HEADER_ROW}", path)
    header = [str(c).strip().lower() if c is not None else "" for c in rows[_SEG_HEADER_ROW - 1]]
    columns, missing = {}, []
    for title, key in _SEG_COLUMNS.items():
        found = [i for i, h in enumerate(header) if h.startswith(title)]
        if found:
            columns[key] = found[0]
        else:
            missing.append(repr(title))
    if missing:  # all of them at once, and what is there instead
        present = ", ".join(repr(h) for h in header if h) or "nothing"
        raise SemgestError(f"the header lacks the column(s) {', '.join(missing)} "
                           f"(it has {present})", path, f"row {_SEG_HEADER_ROW}")
    return columns


def _cell(row: tuple, col: int) -> str | None:
    value = row[col] if col < len(row) else None
    return None if value is None or str(value).strip() == "" else str(value).strip()


def _seg_index(value, path: Path, row: int) -> str | None:
    if value is None:
        return None
    text = f"{value:04d}" if isinstance(value, int) else str(value).strip()
    if not re.fullmatch(r"[0-9]+", text):
        raise SemgestError(f"semantics-aware index {text!r} is not digits", path, f"row {row}")
    return text


def find_seg(root: Path) -> list[ClipSource]:
    """SeG: ``bvh/LABEL_WITH_UNDERSCORES-<take>.bvh`` and ``SeG_list.xlsx`` beside ``bvh/``."""
    bvh_dir = root / "bvh" if (root / "bvh").is_dir() else root
    sheets = sorted(root.glob("*.xlsx"))
    inventory = read_seg_inventory(sheets[0]) if sheets else {}
    if not sheets:
        log.warning("seg: no SeG_list.xlsx in %s; labels come from file names only", root)
    sources, unmatched = [], []
    for path in _files(bvh_dir, ".bvh"):
        parts = _TAKE.match(path.stem)
        entry = inventory.get(seg_label_key(parts["label"]))
        meta = _base_meta("seg", path) | {"speaker": "seg", "matched": entry is not None}
        meta["take"] = int(parts["take"]) if parts["take"] else None
        meta |= entry or {"label": parts["label"].replace("_", " ")}
        if entry is None:
            unmatched.append(path.stem)
        sources.append(ClipSource(path, meta=meta))
    if inventory and unmatched:
        log.warning("seg: %d clips match no row of %s: %s", len(unmatched), sheets[0].name,
                    ", ".join(unmatched[:5]))  # fmt: skip
    return sources


# -- BEAT and BEAT2 ----------------------------------------------------------------------------
# 1_wayne_0_1_1: speaker id, speaker name, recording type, first and last sequence number.
_BEAT_NAME = re.compile(r"^(\d+)_([A-Za-z]+)_(\d+)_(\d+)_(\d+)$")
BEAT_RECORDING_TYPES = {
    0: ("English", "speech"),
    1: ("English", "conversation"),
    2: ("Chinese", "speech"),
    3: ("Chinese", "conversation"),
    4: ("Spanish", "speech"),
    5: ("Spanish", "conversation"),
    6: ("Japanese", "speech"),
    7: ("Japanese", "conversation"),
}
# BEAT's speech recordings are numbered by emotion (its published train/val/test lists).
_BEAT_EMOTIONS = [
    (64, "neutral"), (72, "happiness"), (80, "anger"), (86, "sadness"),
    (94, "contempt"), (102, "surprise"), (110, "fear"), (118, "disgust"),
]  # fmt: skip


def beat_meta(stem: str) -> dict[str, Any]:
    """What a BEAT/BEAT2 file name tells: speaker, language, recording type, emotion."""
    m = _BEAT_NAME.match(stem)
    if m is None:
        return {}
    speaker_id, speaker, kind, first, last = m.groups()
    language, recording = BEAT_RECORDING_TYPES.get(int(kind), (None, None))
    meta = {
        "speaker_id": int(speaker_id),
        "speaker": speaker,
        "language": language,
        "recording": recording,
        "sequence": (int(first), int(last)),
    }
    if recording == "speech":
        meta["emotion"] = next((e for top, e in _BEAT_EMOTIONS if int(first) <= top), None)
    elif recording == "conversation":
        meta["emotion"] = "neutral"
    return meta


def find_beat(root: Path) -> list[ClipSource]:
    """BEAT (v0.2): speaker folders ``1/`` ... with ``1_wayne_0_1_1.{bvh,wav,TextGrid}``.

    BEAT's ``.json`` files hold facial blendshape weights, not words; its ``.txt`` and
    ``.csv`` files hold semantic and emotion annotations. Their paths go into ``meta``.
    """
    sources = []
    for path in _files(root, ".bvh"):
        meta = _base_meta("beat", path) | beat_meta(path.stem)
        extras = {"facial": ".json", "semantic": ".txt", "emotion_file": ".csv"}
        for key, suffix in extras.items():
            if (found := _beside(path, suffix)) is not None:
                meta[key] = str(found)
        words = _beside(path, ".TextGrid")
        sources.append(ClipSource(path, _beside(path, ".wav"), words, meta))
    _report_missing("beat", sources, "audio")
    return sources


_BEAT2_AUDIO_DIRS = ("wave16k",)
_BEAT2_WORD_DIRS = ("textgrid",)


def find_beat2(root: Path) -> list[ClipSource]:
    """BEAT2: SMPL-X ``.npz`` + ``.wav`` + ``.TextGrid``, in one folder or in BEAT2's
    ``smplxflame_30/``, ``wave16k/``, ``textgrid/`` folders (``train_test_split.csv``, when
    present, gives each clip's split)."""
    splits = _beat2_splits(root)
    sources, skipped = [], []
    for path in _files(root, ".npz"):
        if _BEAT_NAME.match(path.stem) is None:
            skipped.append(path.name)  # BEAT2 ships other .npz files (statistics, weights)
            continue
        meta = _base_meta("beat2", path) | beat_meta(path.stem)
        if path.stem in splits:
            meta["split"] = splits[path.stem]
        audio = _beside(path, ".wav", _BEAT2_AUDIO_DIRS)
        words = _beside(path, ".TextGrid", _BEAT2_WORD_DIRS)
        sources.append(ClipSource(path, audio, words, meta))
    if skipped:
        log.info("beat2: %d .npz files are not named like clips: %s", len(skipped), skipped[:3])
    _report_missing("beat2", sources, "audio")
    _report_audio_without_motion("beat2", root, sources)
    return sources


def _beat2_splits(root: Path) -> dict[str, str]:
    path = root / "train_test_split.csv"
    if not path.is_file():
        return {}
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if rows and not {"id", "type"} <= set(rows[0]):
        raise SemgestError("expected columns 'id' and 'type'", path, "line 1")
    return {row["id"]: row["type"] for row in rows}


def _report_audio_without_motion(dataset: str, root: Path, sources: list[ClipSource]) -> None:
    have = {s.motion.stem for s in sources}
    lonely = [p.stem for p in _files(root, ".wav") if p.stem not in have]
    if lonely:
        log.info("%s: %d audio files have no motion and are not clips (e.g. %s)",
                 dataset, len(lonely), lonely[0])  # fmt: skip


# -- ZEGGS ---------------------------------------------------------------------------------------
# 001_Neutral_0_x_1_0, 001_Neutral_0_mirror_x_1_0, or the info.csv names 001_Neutral_0.
_ZEGGS_NAME = re.compile(r"^(\d+)_([A-Za-z]+)_(\d+)(_mirror)?(?:_.*)?$")


def find_zeggs(root: Path) -> list[ClipSource]:
    """ZEGGS: ``001_Neutral_0_x_1_0.bvh`` + ``.wav``; the style is in the name. A mirrored
    take (``..._mirror...``) shares the audio of its original."""
    sources = []
    for path in _files(root, ".bvh"):
        meta = _base_meta("zeggs", path) | {"speaker": "zeggs"}
        m = _ZEGGS_NAME.match(path.stem)
        if m is not None:
            meta |= {"index": int(m[1]), "style": m[2], "take": int(m[3]), "mirror": bool(m[4])}
        audio = _beside(path, ".wav") or _zeggs_unmirrored_audio(path)
        sources.append(ClipSource(path, audio, _words_beside(path), meta))
    _report_missing("zeggs", sources, "audio")
    return sources


def _zeggs_unmirrored_audio(path: Path) -> Path | None:
    original = path.with_name(path.name.replace("_mirror", ""))
    return _beside(original, ".wav") if original != path else None


# -- Bandai Namco ------------------------------------------------------------------------------
# dataset-1_bow_normal_001: subset, content (may contain hyphens), style, take.
_BANDAI_NAME = re.compile(r"^dataset-(\d+)_(.+)_([A-Za-z]+)_(\d+)$")


def find_bandai(root: Path) -> list[ClipSource]:
    """Bandai Namco Research Motion: ``dataset-1_bow_normal_001.bvh`` (content, style)."""
    sources = []
    for path in _files(root, ".bvh"):
        meta = _base_meta("bandai", path) | {"speaker": "bandai"}
        m = _BANDAI_NAME.match(path.stem)
        if m is not None:
            meta |= {"subset": int(m[1]), "content": m[2], "style": m[3], "take": int(m[4])}
        sources.append(ClipSource(path, meta=meta))
    return sources


# -- any folder --------------------------------------------------------------------------------
def find_folder(root: Path) -> list[ClipSource]:
    """Any folder of ``.bvh``/``.npz`` motion with stem-matched ``.wav`` and
    ``.TextGrid``/``.json`` word timings beside it (a TextGrid wins over a JSON)."""
    paths = sorted({p for suffix in MOTION_SUFFIXES for p in _files(root, suffix)})
    sources = [
        ClipSource(p, _beside(p, ".wav"), _words_beside(p), _base_meta("folder", p)) for p in paths
    ]
    return sources


# -- synthetic (semgest.data.synthetic) ---------------------------------------------------------
_SYNTHETIC_META_KEYS = ("speaker", "length_scale", "pitch_semitones", "seconds", "text")


def find_synthetic(root: Path) -> list[ClipSource]:
    """Our synthetic corpus: ``NAME.{bvh,wav,words.json,meta.json}``; the meta file is
    written last, so a clip without it is incomplete and skipped."""
    sources = []
    for meta_path in _files(root, ".meta.json"):
        name = meta_path.name[: -len(".meta.json")]
        motion = meta_path.with_name(name + ".bvh")
        if not motion.is_file():
            continue
        try:
            info = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise SemgestError(f"not a readable clip metadata file ({err})", meta_path) from None
        meta = _base_meta("synthetic", motion) | {"synthetic": True}
        meta |= {k: info[k] for k in _SYNTHETIC_META_KEYS if k in info}
        audio, words = meta_path.with_name(name + ".wav"), meta_path.with_name(name + ".words.json")
        sources.append(ClipSource(motion, audio if audio.is_file() else None,
                                  words if words.is_file() else None, meta))
    _report_missing("synthetic", sources, "audio")
    return sources


# -- registry ------------------------------------------------------------------------------------
READERS: dict[str, tuple[Callable[[Path], list[ClipSource]], str]] = {
    "seg": (find_seg, ".bvh"),
    "beat": (find_beat, ".bvh"),
    "beat2": (find_beat2, ".npz"),
    "zeggs": (find_zeggs, ".bvh"),
    "bandai": (find_bandai, ".bvh"),
    "folder": (find_folder, ".bvh or .npz"),
    "synthetic": (find_synthetic, ".bvh + .meta.json"),
}
