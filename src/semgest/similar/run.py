"""One search for ``semgest library similar``: a library gesture's nearest windows in a
motion base, optionally filtered by a vision model and added to a library, with timings."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from semgest.library import load_library
from semgest.library.inventory import Gesture
from semgest.similar.match import (
    Match,
    MotionBase,
    add_matches_as_variants,
    centred_query,
    default_cache_dir,
    encode_base,
    gesture_query,
    library_mean,
    search,
)
from semgest.similar.vision import Verdict, VisionFilter
from semgest.threads import ensure_threads
from semgest.tokenizer import GestureTokenizer

DEFAULT_TOP = 10  # matches kept when neither top nor threshold is given


@dataclass
class SimilarSearch:
    """What one search found: the matches kept, how many there were before the vision
    filter, its verdicts, the clips added, and the seconds encoding and searching took."""

    gesture: Gesture
    base_spec: str
    base: MotionBase
    matches: list[Match]
    candidates: int
    encode_s: float
    search_s: float
    verdicts: list[Verdict] = field(default_factory=list)
    added: list[str] = field(default_factory=list)


def search_similar(gesture_id: str, base_spec: str, tokenizer_dir: str | Path, *,
                   library: str | Path | None = None, threshold: float | None = None,
                   top: int | None = None, add_to: str | Path | None = None,
                   vision_url: str | None = None, vision_model: str | None = None,
                   variant: int | str = 0, parts: tuple[str, ...] = ("body", "hands"),
                   max_per_file: int | None = None, centre: bool = False, cache: bool = True,
                   progress: bool = False) -> SimilarSearch:
    """The windows of ``base_spec`` nearest to a gesture.

    ``threshold`` keeps matches at most that far, ``top`` the best K (neither given: the best
    10); ``vision_url`` keeps only those a vision chat model confirms; ``add_to`` writes the
    kept ones as new clips of the gesture into a user library (created as a copy of
    ``library``); ``centre`` moves the gesture's latent from the library's domain to the
    base's. ``variant`` is a clip's position or name (a string of digits is a position).
    """
    ensure_threads()
    if top is None and threshold is None:
        top = DEFAULT_TOP
    lib = load_library(library)
    gesture = lib.get(gesture_id)
    if isinstance(variant, str) and variant.isdigit():
        variant = int(variant)
    tokenizer = GestureTokenizer.from_pretrained(Path(tokenizer_dir))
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
    found = SimilarSearch(gesture, base_spec, base, matches, len(matches),
                          round(encoded - started, 3), round(time.perf_counter() - encoded, 4))
    if vision_url:
        vision = VisionFilter(vision_url, vision_model)
        found.matches = vision.filter(matches, gesture)
        found.verdicts = list(vision.verdicts)
    if add_to:
        found.added = add_matches_as_variants(add_to, gesture.id, found.matches, source=lib)
    return found
