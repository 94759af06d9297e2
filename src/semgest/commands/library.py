"""``semgest library similar``: the text of a similar-gesture search."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

from semgest.similar.match import Match
from semgest.similar.run import SimilarSearch, search_similar
from semgest.synth.models import PACKAGE_MODELS

TOKENIZER_VARIABLE = "SEMGEST_TOKENIZER"


def similar_command(gesture_id: str, base_spec: str, *, tokenizer_dir: str | Path | None = None,
                    json_out: bool = False, add_to: str | Path | None = None,
                    vision_url: str | None = None, **search) -> str:
    """The matches as a table with a heading, or one JSON object with ``json_out``. The
    tokenizer is ``tokenizer_dir``, else ``$SEMGEST_TOKENIZER``, else the packaged demo's;
    ``search`` goes to :func:`semgest.similar.run.search_similar`."""
    tokenizer_dir = (tokenizer_dir or os.environ.get(TOKENIZER_VARIABLE)
                     or PACKAGE_MODELS / "tokenizer")
    found = search_similar(gesture_id, base_spec, tokenizer_dir, add_to=add_to,
                           vision_url=vision_url, **search)
    if json_out:
        return similar_json(found, add_to)
    gesture, base = found.gesture, found.base
    lines = [f"{gesture.id} ({gesture.label}) in {base_spec}: {len(base.motions)} clips, "
             f"{base.seconds / 60:.1f} min, encoded in {found.encode_s:.1f} s "
             f"({base.cached} cached), searched in {found.search_s:.3f} s",
             matches_table(found.matches)]
    if vision_url:
        lines.append(f"vision filter kept {len(found.matches)} of {found.candidates}")
    if add_to:
        lines.append(f"added {len(found.added)} clips to {gesture.id} in {add_to}: "
                     + (", ".join(found.added) or "none new"))
    return "\n".join(lines)


def similar_json(found: SimilarSearch, add_to: str | Path | None = None) -> str:
    verdicts = [{"file": v.match.file, "start_s": v.match.start_s, "keep": v.keep,
                 "answer": v.answer} for v in found.verdicts]
    return matches_json(found.gesture.id, found.base_spec, found.matches,
                        label=found.gesture.label, base_seconds=round(found.base.seconds, 2),
                        base_clips=len(found.base.motions), cached_clips=found.base.cached,
                        candidates=found.candidates, vision=verdicts or None, added=found.added,
                        library=str(add_to) if add_to else None, encode_s=found.encode_s,
                        search_s=found.search_s)


def matches_table(matches: Sequence[Match]) -> str:
    """One line per match: rank, distance, file, window, label."""
    if not matches:
        return "no matches"
    lines = []
    for k, m in enumerate(matches, 1):
        label = f"  [{m.label}]" if m.label else ""
        lines.append(f"{k:>3}  {m.distance:8.4f}  {m.name or Path(m.file).name}  "
                     f"{m.start_s:7.2f}-{m.end_s:.2f} s{label}")
    return "\n".join(lines)


def matches_json(gesture_id: str, spec: str, matches: Sequence[Match], **extra) -> str:
    return json.dumps({"gesture": gesture_id, "base": spec,
                       "matches": [m.to_dict() for m in matches], **extra})
