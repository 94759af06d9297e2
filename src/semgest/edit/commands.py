"""What ``semgest library similar`` does, as a plain function returning the text to print."""

from __future__ import annotations

import os
import time
from pathlib import Path

from semgest.errors import SemgestError

TOKENIZER_VARIABLE = "SEMGEST_TOKENIZER"
DEFAULT_TOP = 10  # matches listed when neither --top nor --threshold is given


def similar_command(gesture_id: str, base_spec: str, *, library: str | Path | None = None,
                    tokenizer_dir: str | Path | None = None, threshold: float | None = None,
                    top: int | None = None, json_out: bool = False,
                    add_to: str | Path | None = None, vision_url: str | None = None,
                    vision_model: str | None = None, variant: int | str = 0,
                    parts: tuple[str, ...] = ("body", "hands"),
                    max_per_file: int | None = None, centre: bool = False, cache: bool = True,
                    progress: bool = False) -> str:
    """``semgest library similar ID --in SPEC``: the windows of SPEC nearest to a gesture.

    ``--threshold`` keeps matches at most that far, ``--top`` the best K (neither given: the
    best 10); ``--vision-url`` keeps only those a vision chat model confirms; ``--add-to DIR``
    writes the kept ones as new clips of the gesture into a user library (created as a copy
    of ``library``); ``centre`` moves the gesture's latent from the library's domain to the
    base's. ``variant`` is a clip's position or name (a string of digits is a position).
    """

    from semgest.edit.similar import (
        add_matches_as_variants,
        centred_query,
        default_cache_dir,
        encode_base,
        gesture_query,
        library_mean,
        matches_json,
        matches_table,
        search,
    )
    from semgest.library import load_library
    from semgest.threads import ensure_threads
    from semgest.tokenizer import GestureTokenizer

    ensure_threads()
    if top is None and threshold is None:
        top = DEFAULT_TOP
    lib = load_library(library)
    gesture = lib.get(gesture_id)
    if isinstance(variant, str) and variant.isdigit():
        variant = int(variant)
    tokenizer = GestureTokenizer.from_pretrained(_tokenizer_dir(tokenizer_dir))
    query = gesture_query(tokenizer, lib, gesture.id, variant)
    library_centre = library_mean(tokenizer, lib) if centre else None
    started = time.perf_counter()
    base = encode_base(tokenizer, base_spec, cache_dir=default_cache_dir() if cache else None,
                       progress=progress)
    encoded = time.perf_counter()
    if library_centre is not None:
        query = centred_query(query, library_centre, base)
    matches = search(base, query, top=top, threshold=threshold, parts=parts,
                     max_per_file=max_per_file)
    searched = time.perf_counter()
    candidates = len(matches)
    verdicts = []
    if vision_url:
        from semgest.edit.vision import VisionFilter

        vision = VisionFilter(vision_url, vision_model)
        matches = vision.filter(matches, gesture)
        verdicts = [{"file": v.match.file, "start_s": v.match.start_s, "keep": v.keep,
                     "answer": v.answer} for v in vision.verdicts]
    added = add_matches_as_variants(add_to, gesture.id, matches, source=lib) if add_to else []
    timing = {"encode_s": round(encoded - started, 3), "search_s": round(searched - encoded, 4)}
    if json_out:
        return matches_json(gesture.id, base_spec, matches, label=gesture.label,
                            base_seconds=round(base.seconds, 2), base_clips=len(base.motions),
                            cached_clips=base.cached, candidates=candidates,
                            vision=verdicts or None, added=added,
                            library=str(add_to) if add_to else None, **timing)
    lines = [f"{gesture.id} ({gesture.label}) in {base_spec}: {len(base.motions)} clips, "
             f"{base.seconds / 60:.1f} min, encoded in {timing['encode_s']:.1f} s "
             f"({base.cached} cached), searched in {timing['search_s']:.3f} s",
             matches_table(matches)]
    if vision_url:
        lines.append(f"vision filter kept {len(matches)} of {candidates}")
    if add_to:
        lines.append(f"added {len(added)} clips to {gesture.id} in {add_to}: "
                     + (", ".join(added) or "none new"))
    return "\n".join(lines)


def _tokenizer_dir(tokenizer_dir: str | Path | None) -> Path:
    value = tokenizer_dir or os.environ.get(TOKENIZER_VARIABLE)
    if not value:
        raise SemgestError(f"no tokenizer given: --tokenizer DIR or ${TOKENIZER_VARIABLE}")
    return Path(value)
