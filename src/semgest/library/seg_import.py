"""Import a licensed SeG copy as a gesture library that points at the BVH files in place.

SeG (the paper's Semantic Gesture dataset) may not be redistributed, so the import writes
only an inventory: each gesture's meta-information from ``SeG_list.xlsx``, the official
semantics-aware index as ``official_id``, and its clips as *absolute* paths into the
user's copy, each with the stroke found by :mod:`semgest.library.strokes`. Nothing of the
motion is copied. Clips are matched to gestures by file name (``LABEL_WITH_UNDERSCORES-
<take>.bvh``); gestures without clips and clips without gestures are reported, not fatal.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from semgest.data.readers import find_seg, read_seg_inventory, seg_label_key
from semgest.errors import SemgestError
from semgest.library.identifiers import assign_semantic_ids
from semgest.library.inventory import Inventory, parse_inventory, save_inventory
from semgest.library.strokes import StrokeResult, detect_stroke
from semgest.motion.bvh import load_bvh

SHEET_NAME = "SeG_list.xlsx"
INVENTORY_NAME = "inventory.yaml"
_TRAILING_SOURCE_TAG = re.compile(r"\s*\[\d+\]\s*$")  # "... muscles. [1]"
SEG_LICENCE = "non-commercial research licence, not redistributable (LICENSE-SeG.pdf)"


@dataclass
class SegImport:
    """What an import produced and what it could not match."""

    inventory: Inventory
    gestures_without_clips: list[str] = field(default_factory=list)  # labels
    clips_without_gestures: list[Path] = field(default_factory=list)
    path: Path | None = None  # the inventory file written, if any

    def report(self) -> str:
        """A few lines for the terminal: counts, then every unmatched name."""
        n_clips = sum(len(g.clips) for g in self.inventory.gestures)
        lines = [f"imported {len(self.inventory.gestures)} SeG gestures with {n_clips} clips"]
        if self.path is not None:
            lines[0] += f" into {self.path}"
        if self.gestures_without_clips:
            lines.append(f"{len(self.gestures_without_clips)} gestures have no clip (left out): "
                         + ", ".join(self.gestures_without_clips))
        if self.clips_without_gestures:
            lines.append(f"{len(self.clips_without_gestures)} clips match no gesture: "
                         + ", ".join(p.name for p in self.clips_without_gestures))
        return "\n".join(lines)


def import_seg(seg_dir: str | Path, out_dir: str | Path, *, strokes: bool = True,
               ids: str | None = None, seed: int = 0,
               echo: Callable[[str], None] | None = print) -> SegImport:
    """``semgest library import-seg SEG_DIR -o DIR``: write ``DIR/inventory.yaml``.

    ``ids`` ("semantic" or "naive") also assigns ``semantic_id``s; ``echo`` (None: quiet)
    gets the report, and a progress bar runs while strokes are found.
    """
    result = read_seg(seg_dir, strokes=strokes, progress=echo is not None)
    if ids is not None:
        result.inventory = assign_semantic_ids(result.inventory, ids, seed=seed)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result.path = save_inventory(result.inventory, out_dir / INVENTORY_NAME)
    if echo is not None:
        echo(result.report())
    return result


def read_seg(seg_dir: str | Path, *, strokes: bool = True, progress: bool = False) -> SegImport:
    """The SeG copy at ``seg_dir`` as an inventory, without writing anything."""
    seg_dir = Path(seg_dir).expanduser().resolve()
    sheet = seg_dir / SHEET_NAME
    if not sheet.is_file():
        raise SemgestError(f"no {SHEET_NAME} here: not a SeG copy", seg_dir)
    rows = read_seg_inventory(sheet)  # {label key: meta}, in sheet order
    clips = _clips_by_gesture(seg_dir, rows)
    if not clips:
        raise SemgestError("no .bvh clips here or in bvh/: not a SeG copy", seg_dir)
    matched = [p for key, paths in clips.items() if key is not None for p in paths]
    found = find_strokes(matched, progress) if strokes else {}
    entries = [_gesture_entry(meta, clips[key], found)
               for key, meta in rows.items() if clips.get(key)]
    inventory = parse_inventory(
        {"name": "seg", "description": f"SeG imported from {seg_dir}; {SEG_LICENCE}",
         "fps": 60, "gestures": _unique_ids(entries)},
        sheet,
    )
    return SegImport(
        inventory,
        gestures_without_clips=[m["label"] for key, m in rows.items() if not clips.get(key)],
        clips_without_gestures=clips.get(None, []),
    )


def find_strokes(paths: list[Path], progress: bool = False) -> dict[Path, StrokeResult]:
    """The detected stroke of every BVH file (a fraction of a second each)."""
    return {path: detect_stroke(load_bvh(path))
            for path in tqdm(paths, desc="finding strokes", unit="clip", disable=not progress)}


# -- matching -------------------------------------------------------------------------------
def _clips_by_gesture(seg_dir: Path, rows: dict[str, dict]) -> dict[str | None, list[Path]]:
    """BVH paths by the label key of their gesture; ``None`` collects the unmatched."""
    found: dict[str | None, list[Path]] = {}
    for source in find_seg(seg_dir):
        key = seg_label_key(source.meta["label"])
        found.setdefault(key if key in rows else None, []).append(source.motion.absolute())
    return found


# -- one gesture ----------------------------------------------------------------------------
def _gesture_entry(meta: dict, paths: list[Path], found: dict[Path, StrokeResult]) -> dict:
    paths = sorted(paths, key=_take_number)
    hands = {found[p].hands for p in paths if p in found}
    return {
        "id": gesture_slug(meta["label"]),
        "label": meta["label"],
        "description": clean_text(meta.get("description")),
        "meaning": clean_text(meta.get("contextual_meaning")),
        "examples": [clean_text(meta.get("example"))] if meta.get("example") else [],
        "source": f"SeG motion capture; meta-information source {meta.get('copyright_source')}"
                  f" of {SHEET_NAME}; {SEG_LICENCE}",
        "official_id": meta.get("index"),
        "hands": hands.pop() if len(hands) == 1 else "both",  # all its clips agree, or both
        "clips": [_clip_entry(p, found.get(p)) for p in paths],
    }


def _clip_entry(path: Path, found: StrokeResult | None) -> dict:
    entry: dict = {"name": f"seg-{_take_number(path)}", "bvh": str(path)}
    if found is not None:
        entry["stroke"] = [round(found.stroke[0], 3), round(found.stroke[1], 3)]
    return entry


def _take_number(path: Path) -> int:
    match = re.search(r"-(\d+)$", path.stem)
    return int(match.group(1)) if match else 0


def clean_text(text: str | None) -> str:
    """Cell text without the trailing source tag (`` [1]``) and with single spaces."""
    return " ".join(_TRAILING_SOURCE_TAG.sub("", text or "").split())


def gesture_slug(label: str) -> str:
    """``FINGERS 'FIVE'`` -> ``fingers_five``: a valid inventory identifier."""
    return re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_") or "gesture"


def _unique_ids(entries: list[dict]) -> list[dict]:
    """Labels that slug alike (``A-B`` and ``A B``) get ``_2``, ``_3``... in sheet order."""
    seen: dict[str, int] = {}
    for entry in entries:
        base = entry["id"]
        seen[base] = seen.get(base, 0) + 1
        if seen[base] > 1:
            entry["id"] = f"{base}_{seen[base]}"
    return entries
