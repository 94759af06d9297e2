"""Still outputs: a contact sheet (a grid of frames in one PNG) and one PNG per frame."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from semgest.errors import SemgestError
from semgest.motion.motion import Motion
from semgest.render.frames import FrameRenderer
from semgest.render.output import check_writable_folder, save_png
from semgest.render.overlay import draw_footer, draw_title
from semgest.render.style import DEFAULT_STYLE

GAP = 6  # pixels between tiles
SHEET_BACKGROUND = (255, 255, 255)


def even_frames(motion: Motion, count: int = 12) -> list[int]:
    """``count`` frames spread evenly from the first to the last."""
    count = max(1, min(count, motion.num_frames))
    return np.linspace(0, motion.num_frames - 1, count).round().astype(int).tolist()


def render_contact_sheet(
    motion: Motion,
    frames: Sequence[int] | None,
    path: str | Path,
    *,
    compare: Motion | None = None,
    columns: int | None = None,
    labels: bool = True,
    tile_size: tuple[int, int] = (400, 400),
    view: str = "upper",
    title: str | None = None,
    panel_labels: Sequence[str] | None = None,
) -> Path:
    """Write a PNG grid of ``frames`` (None: 12 spread over the clip), row by row.

    ``labels`` puts the frame number and time under each tile; ``compare`` makes each tile
    two panels wide. Returns the path written.
    """
    frames = even_frames(motion) if frames is None else [int(f) for f in frames]
    if not frames:
        raise SemgestError("no frames given for the contact sheet")
    renderer = FrameRenderer(motion, compare=compare, size=tile_size, view=view,
                             labels=panel_labels)
    tiles = [renderer.render(f) for f in frames]
    footers = [_footer(f, motion.fps) for f in frames] if labels else None
    sheet = _grid(tiles, footers, columns, title)
    return save_png(sheet, path)


def render_frames_to_pngs(
    motion: Motion,
    frames: Sequence[int],
    out_dir: str | Path,
    **options,
) -> list[Path]:
    """One ``frame_000123.png`` per frame in ``out_dir``; ``options`` as for render_frames."""
    folder = check_writable_folder(out_dir)
    renderer = FrameRenderer(motion, **options)
    return [save_png(renderer.render(int(f)), folder / f"frame_{int(f):06d}.png")
            for f in frames]


def _footer(frame: int, fps: float) -> str:
    return f"frame {frame}  ·  {frame / fps:.2f} s"


def _grid(tiles: list[Image.Image], footers: list[str] | None, columns: int | None,
          title: str | None) -> Image.Image:
    width, height = tiles[0].size
    columns = columns or _square_columns(len(tiles), width, height)
    if columns < 1:
        raise SemgestError(f"columns must be at least 1, got {columns}")
    rows = math.ceil(len(tiles) / columns)
    footer_h = max(16, round(height * 0.07)) if footers else 0
    title_h = max(24, round(height * 0.09)) if title else 0
    cell_w, cell_h = width + GAP, height + footer_h + GAP
    sheet = Image.new("RGB", (columns * cell_w + GAP, title_h + rows * cell_h + GAP),
                      SHEET_BACKGROUND)
    if title:
        draw_title(sheet, title, DEFAULT_STYLE, size=round(title_h * 0.5))
    for k, tile in enumerate(tiles):
        x = GAP + (k % columns) * cell_w
        y = title_h + GAP + (k // columns) * cell_h
        sheet.paste(tile, (x, y))
        if footers:
            band = Image.new("RGB", (width, footer_h), SHEET_BACKGROUND)
            draw_footer(band, footers[k], 0, DEFAULT_STYLE)
            sheet.paste(band, (x, y + height))
    return sheet


def _square_columns(count: int, width: int, height: int) -> int:
    """Columns that make the sheet roughly square."""
    return max(1, min(count, math.ceil(math.sqrt(count * height / width))))
