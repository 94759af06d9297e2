"""A contact sheet of matches: one row per window, a few frames each, labelled."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from PIL import Image

from semgest.errors import SemgestError
from semgest.motion.motion import Motion
from semgest.render import render_frames
from semgest.render.output import save_png
from semgest.render.overlay import draw_label
from semgest.render.style import DEFAULT_STYLE
from semgest.similar.match import Match
from semgest.similar.vision import load_window_motion, window_frames

GAP = 4
Row = tuple[Motion, float, float, str]  # motion, window start and end (s), label


def window_strip(motion: Motion, start_s: float, end_s: float, label: str, frames: int = 5,
                 tile: int = 180) -> Image.Image:
    """``frames`` tiles spread over the window, side by side; the label on the first."""
    picks = window_frames(motion, start_s, end_s, frames)
    part = motion.slice(picks[0], picks[-1] + 1)
    tiles = render_frames(part, [f - picks[0] for f in picks], size=(tile, tile))
    strip = Image.new("RGB", (len(tiles) * (tile + GAP) - GAP, tile), (255, 255, 255))
    for k, im in enumerate(tiles):
        strip.paste(im, (k * (tile + GAP), 0))
    draw_label(strip, label, 0, 0, DEFAULT_STYLE)
    return strip


def render_rows(rows: Sequence[Row], path: str | Path, *, frames: int = 5, tile: int = 180
                ) -> Path:
    """Stack one strip per row into a PNG at ``path``."""
    if not rows:
        raise SemgestError("nothing to put on the contact sheet")
    strips = [window_strip(m, s, e, label, frames, tile) for m, s, e, label in rows]
    width = max(s.width for s in strips) + 2 * GAP
    sheet = Image.new("RGB", (width, sum(s.height + GAP for s in strips) + GAP),
                      (255, 255, 255))
    y = GAP
    for s in strips:
        sheet.paste(s, (GAP, y))
        y += s.height + GAP
    return save_png(sheet, path)


def match_rows(library, gesture_id: str, matches: Sequence[Match], query_window=None,
               variant: int | str = 0) -> list[Row]:
    """The gesture's own stroke window, then each match, as sheet rows."""
    gesture = library.get(gesture_id)
    motion = library.motion(gesture.id, variant)
    start, end = query_window or (0.0, motion.seconds)
    rows: list[Row] = [(motion, start, end, f"{gesture.id} (library) {start:.2f}-{end:.2f} s")]
    for k, m in enumerate(matches, 1):
        label = f"#{k} d={m.distance:.1f} {m.name} {m.start_s:.2f}-{m.end_s:.2f} s"
        rows.append((load_window_motion(m), m.start_s, m.end_s, label))
    return rows
