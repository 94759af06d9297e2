"""Text drawn at output resolution: title, panel labels, the caption track."""

from __future__ import annotations

import functools
from collections.abc import Sequence

from PIL import Image, ImageDraw, ImageFont

from semgest.errors import SemgestError
from semgest.render.style import Style

Caption = tuple[float, float, str]


@functools.lru_cache(maxsize=32)
def font(size: int, bold: bool = False) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    """DejaVu Sans where installed, else Pillow's bundled scalable font."""
    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    try:
        return ImageFont.truetype(name, size)
    except OSError:
        return ImageFont.load_default(size=size)


def check_captions(captions: Sequence[Caption] | None) -> list[Caption]:
    """Validate a caption track: (start_s, end_s, text) with start <= end."""
    checked: list[Caption] = []
    for k, item in enumerate(captions or []):
        try:
            start, end, text = item
            start, end = float(start), float(end)
        except (TypeError, ValueError):
            raise SemgestError(
                f"caption {k} is {item!r}, expected (start_s, end_s, text)"
            ) from None
        if end < start:
            raise SemgestError(f"caption {k} ({text!r}) ends at {end} s before it starts")
        checked.append((start, end, str(text)))
    return sorted(checked, key=lambda c: c[0])


def active_captions(captions: Sequence[Caption], time_s: float, most: int = 3) -> list[str]:
    lines = [text for start, end, text in captions if start <= time_s < end and text.strip()]
    return lines[-most:]


def draw_title(image: Image.Image, title: str, style: Style, size: int | None = None) -> int:
    """Centred at the top; returns the height it took, so labels can sit below it."""
    size = size or max(12, round(image.height * 0.036))
    f = font(size, bold=True)
    draw = ImageDraw.Draw(image)
    text = _fit(draw, title, f, image.width * 0.94)
    width = draw.textlength(text, font=f)
    pad = round(size * 0.5)
    draw.text(((image.width - width) / 2, pad), text, font=f, fill=style.text)
    return pad + size + pad // 2


def draw_label(image: Image.Image, text: str, left: int, top: int, style: Style) -> None:
    """A small pill naming a panel (compare mode)."""
    size = max(10, round(image.height * 0.028))
    f = font(size, bold=True)
    draw = ImageDraw.Draw(image, "RGBA")
    pad = round(size * 0.45)
    x, y = left + pad * 2, top + pad * 2
    width = draw.textlength(text, font=f)
    draw.rounded_rectangle((x - pad, y - pad, x + width + pad, y + size + pad),
                           radius=pad * 1.5, fill=style.label_fill)
    draw.text((x, y), text, font=f, fill=style.text)


def draw_captions(image: Image.Image, lines: list[str], style: Style) -> None:
    """Active captions, centred near the bottom on a translucent dark band."""
    if not lines:
        return
    size = max(11, round(image.height * 0.04))
    f = font(size)
    draw = ImageDraw.Draw(image, "RGBA")
    texts = [_fit(draw, line, f, image.width * 0.9) for line in lines]
    line_h = round(size * 1.3)
    pad = round(size * 0.4)
    bottom = image.height - round(size * 0.7)
    top = bottom - line_h * len(texts)
    widest = max(draw.textlength(t, font=f) for t in texts)
    x0 = (image.width - widest) / 2
    draw.rounded_rectangle((x0 - 2 * pad, top - pad, x0 + widest + 2 * pad, bottom + pad),
                           radius=pad * 2, fill=style.caption_fill)
    for k, text in enumerate(texts):
        width = draw.textlength(text, font=f)
        y = top + k * line_h + (line_h - size) / 2 - size * 0.1
        draw.text(((image.width - width) / 2, y), text, font=f, fill=style.caption_text)


def draw_footer(image: Image.Image, text: str, top: int, style: Style) -> None:
    """One line centred in the band below a contact-sheet tile."""
    size = max(10, round((image.height - top) * 0.6))
    f = font(size)
    draw = ImageDraw.Draw(image)
    width = draw.textlength(text, font=f)
    draw.text(((image.width - width) / 2, top + (image.height - top - size) / 2 - 1), text,
              font=f, fill=style.text)


def _fit(draw: ImageDraw.ImageDraw, text: str, f, max_width: float) -> str:
    """Cut ``text`` with an ellipsis so it fits ``max_width`` pixels."""
    if draw.textlength(text, font=f) <= max_width:
        return text
    while text and draw.textlength(text + "…", font=f) > max_width:
        text = text[:-1]
    return text.rstrip() + "…"
