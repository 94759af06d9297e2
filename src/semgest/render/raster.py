"""Software rasterisation with Pillow: depth-sorted shaded capsules on a supersampled canvas.

Drawing happens at ``SUPERSAMPLE`` times the output size and is box-filtered down, which
antialiases every edge for the price of one ``Image.reduce``.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

from semgest.render.camera import Camera
from semgest.render.figure import Figure
from semgest.render.style import Style

SUPERSAMPLE = 2
HIGHLIGHT_OFFSET = (-0.3, -0.34)  # light from the upper left, in units of the radius
HIGHLIGHT_SIZE = 0.4


# -- background ---------------------------------------------------------------------------
def background(camera: Camera, floor_y: float | None, around: np.ndarray, height: float,
               style: Style) -> Image.Image:
    """Gradient and floor grid (``floor_y`` None: no floor), drawn once: the camera is fixed."""
    width, h = camera.size
    ramp = np.linspace(0.0, 1.0, h)[:, None]
    top, bottom = np.array(style.background_top, float), np.array(style.background_bottom, float)
    rows = (top + (bottom - top) * ramp).astype(np.uint8)
    image = Image.fromarray(np.repeat(rows[:, None, :], width, axis=1), "RGB")
    if floor_y is not None:
        _floor_grid(ImageDraw.Draw(image), camera, floor_y, around, height, style)
    return image


def _floor_grid(draw, camera: Camera, floor_y, around, height, style: Style) -> None:
    step = _nice_step(height / 4)
    half = 2.5 * height
    cx, cz = (np.round(np.asarray(around)[[0, 2]] / step) * step).tolist()
    ticks = np.arange(-half, half + step / 2, step)
    lines = [((cx + t, cz - half), (cx + t, cz + half)) for t in ticks]
    lines += [((cx - half, cz + t), (cx + half, cz + t)) for t in ticks]
    far = camera.depth_and_plane(np.array([cx, floor_y, cz - half]))[0]
    for (xa, za), (xb, zb) in lines:
        _grid_line(draw, camera, np.array([[xa, floor_y, za], [xb, floor_y, zb]]), far, style)


def _grid_line(draw, camera: Camera, line: np.ndarray, far: float, style: Style) -> None:
    """One grid line in short pieces, each fading towards the background with distance."""
    pieces = np.linspace(line[0], line[1], 25)
    px, depth = camera.project(pieces)
    in_front = depth > 10.0  # cm; points behind the camera project nowhere sensible
    width = max(1, round(SUPERSAMPLE * 0.9))
    grid, back = np.array(style.grid, float), np.array(style.background_bottom, float)
    for k in range(len(pieces) - 1):
        if not (in_front[k] and in_front[k + 1]):
            continue
        fade = float(np.clip((depth[k] + depth[k + 1]) / 2 / far, 0.0, 1.0)) ** 2
        color = tuple(int(c) for c in grid + (back - grid) * fade)
        draw.line([tuple(px[k]), tuple(px[k + 1])], fill=color, width=width)


def _nice_step(value: float) -> float:
    """10, 20, 25 or 50 times a power of ten: grid spacing a person would choose."""
    power = 10 ** math.floor(math.log10(value))
    return min((m * power for m in (1, 2, 2.5, 5, 10)), key=lambda s: abs(s - value))


def _shadow_box(camera: Camera, centre: np.ndarray, floor_y: float, height: float):
    """Pixel box of a contact shadow on the floor under ``centre``."""
    rim = [(0.13, 0.0), (-0.13, 0.0), (0.0, 0.09), (0.0, -0.09)]
    pts = np.array([[centre[0] + dx * height, floor_y, centre[2] + dz * height] for dx, dz in rim])
    px, _ = camera.project(pts)
    (x0, y0), (x1, y1) = px.min(axis=0), px.max(axis=0)
    return float(x0), float(y0), float(x1), float(y1)


def _draw_shadow(image: Image.Image, box, style: Style) -> None:
    """Soft: three nested translucent ellipses."""
    x0, y0, x1, y1 = box
    draw = ImageDraw.Draw(image, "RGBA")
    for shrink, alpha in ((0.0, 0.45), (0.18, 0.7), (0.36, 1.0)):
        dx, dy = shrink * (x1 - x0) / 2, shrink * (y1 - y0) / 2
        draw.ellipse((x0 + dx, y0 + dy, x1 - dx, y1 - dy),
                     fill=(20, 24, 32, int(style.shadow_alpha * alpha / 2)))


# -- the character --------------------------------------------------------------------------
def render_figure(base: Image.Image, base_small: Image.Image, figure: Figure, frame: int,
                  camera: Camera, reference_depth: float, floor_y: float | None,
                  style: Style) -> Image.Image:
    """One output-size frame: ``figure`` drawn on the supersampled ``base`` and reduced.

    Only the box around the character is copied, drawn and reduced; the rest comes from
    ``base_small`` (``base`` already reduced), which roughly halves the cost of a frame.
    """
    px, depth = camera.project(figure.points[frame])
    scale = camera.focal / depth  # pixels per cm at each point
    boxes = [_figure_box(px, scale, figure)]
    if floor_y is not None:
        boxes.append(_shadow_box(camera, figure.points[frame, figure.pelvis], floor_y,
                                 figure.height))
    box = _aligned_box(boxes, base.size)
    out = base_small.copy()
    if box is None:
        return out
    region = base.crop(box)
    origin = np.array(box[:2], dtype=np.float64)
    if floor_y is not None:
        x0, y0, x1, y1 = boxes[1]
        _draw_shadow(region, (x0 - box[0], y0 - box[1], x1 - box[0], y1 - box[1]), style)
    _draw_parts(region, figure, px - origin, depth, scale, reference_depth, style)
    out.paste(region.reduce(SUPERSAMPLE), (box[0] // SUPERSAMPLE, box[1] // SUPERSAMPLE))
    return out


def _figure_box(px: np.ndarray, scale: np.ndarray, figure: Figure):
    """Pixel box of everything drawn: the points grown by the thickest part."""
    thickest = max(float(figure.radii.max(initial=0.0)),
                   max((p.margin for p in figure.plates), default=0.0))
    pad = thickest * float(scale.max()) + 4 * SUPERSAMPLE
    (x0, y0), (x1, y1) = px.min(axis=0), px.max(axis=0)
    return x0 - pad, y0 - pad, x1 + pad, y1 + pad


def _aligned_box(boxes, size) -> tuple[int, int, int, int] | None:
    """Union of ``boxes``, clipped to the image, on multiples of the supersampling factor."""
    x0 = min(b[0] for b in boxes)
    y0 = min(b[1] for b in boxes)
    x1 = max(b[2] for b in boxes)
    y1 = max(b[3] for b in boxes)
    if not all(map(math.isfinite, (x0, y0, x1, y1))):
        return (0, 0, size[0], size[1])
    s = SUPERSAMPLE
    x0, y0 = max(0, int(x0) // s * s), max(0, int(y0) // s * s)
    x1, y1 = min(size[0], -(-int(x1 + 1) // s) * s), min(size[1], -(-int(y1 + 1) // s) * s)
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def _draw_parts(image: Image.Image, figure: Figure, px: np.ndarray, depth: np.ndarray,
                scale: np.ndarray, reference_depth: float, style: Style) -> None:
    """Every capsule and plate, far to near (painter's algorithm)."""
    shade = _brightness(depth, reference_depth, figure.height, style)
    seg_shade = shade[figure.segments].mean(axis=1)
    seg_colors = _layer_colors(figure.colors * seg_shade[:, None], style)
    seg_radii = (figure.radii * scale[figure.segments]).tolist()
    draw = ImageDraw.Draw(image)
    xy = px.tolist()
    rims = (style.rim_px * SUPERSAMPLE, style.finger_rim_px * SUPERSAMPLE)
    segments = figure.segments.tolist()
    detail = figure.detail.tolist()
    n_seg = len(segments)
    for k in _depth_order(figure, depth):
        if k < n_seg:
            a, b = segments[k]
            _shaded_capsule(draw, xy[a], xy[b], seg_radii[k], seg_colors[k], rims[detail[k]],
                            not detail[k])
        else:
            plate = figure.plates[k - n_seg]
            idx = plate.points
            color = np.array(plate.color, float) * float(shade[idx].mean())
            margin = plate.margin * float(scale[idx].mean())
            _plate(draw, px[idx], margin, _layer_colors(color[None], style)[0], rims[plate.detail])


def _depth_order(figure: Figure, depth: np.ndarray) -> list[int]:
    """Segments then plates, indexed as one list, farthest first."""
    keys = depth[figure.segments].mean(axis=1) + figure.sort_bias
    if figure.plates:
        plates = [depth[p.points].mean() + p.sort_bias for p in figure.plates]
        keys = np.concatenate([keys, plates])
    return np.argsort(-keys, kind="stable").tolist()


def _brightness(depth: np.ndarray, reference: float, height: float, style: Style) -> np.ndarray:
    """Nearer than the character's centre: brighter; farther: dimmer (depth cue)."""
    nearness = np.clip((reference - depth) / (0.25 * height), -1.0, 1.0)
    return 1.0 + style.depth_brightening * nearness


def _layer_colors(colors: np.ndarray, style: Style) -> list[tuple[tuple[int, ...], ...]]:
    """Per part: (rim, body, highlight) colours as int tuples, computed in one go."""
    body = np.clip(colors, 0, 255)
    rim = body * style.rim_factor
    lit = body + (255 - body) * style.highlight_mix
    layers = np.stack([rim, body, lit], axis=1).astype(np.int64)
    return [tuple(map(tuple, part)) for part in layers.tolist()]


def _shaded_capsule(draw, a, b, radii, colors, rim_px: float, highlight: bool) -> None:
    ra, rb = radii
    rim, body, lit = colors
    _capsule(draw, a, b, ra + rim_px, rb + rim_px, rim)
    _capsule(draw, a, b, ra, rb, body)
    if highlight:
        ox, oy = HIGHLIGHT_OFFSET
        a2 = (a[0] + ox * ra, a[1] + oy * ra)
        b2 = (b[0] + ox * rb, b[1] + oy * rb)
        _capsule(draw, a2, b2, ra * HIGHLIGHT_SIZE, rb * HIGHLIGHT_SIZE, lit)


def _capsule(draw, a, b, ra: float, rb: float, fill) -> None:
    """Two discs joined by the quad between them (exact enough for slowly tapering bones)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dx, dy)
    if length > 1e-6:
        nx, ny = -dy / length, dx / length
        draw.polygon(
            [(a[0] + nx * ra, a[1] + ny * ra), (b[0] + nx * rb, b[1] + ny * rb),
             (b[0] - nx * rb, b[1] - ny * rb), (a[0] - nx * ra, a[1] - ny * ra)],
            fill=fill,
        )
    draw.ellipse((a[0] - ra, a[1] - ra, a[0] + ra, a[1] + ra), fill=fill)
    draw.ellipse((b[0] - rb, b[1] - rb, b[0] + rb, b[1] + rb), fill=fill)


def _plate(draw, corners: np.ndarray, margin: float, colors, rim_px: float) -> None:
    """The hull grown by ``margin`` (a polygon plus a capsule on each edge), with a rim."""
    hull = convex_hull(corners).tolist()
    if not hull:
        return
    edges = list(zip(hull, hull[1:] + hull[:1], strict=True))
    rim, body, _ = colors
    for fill, grow in ((rim, rim_px), (body, 0.0)):
        for a, b in edges:
            _capsule(draw, a, b, margin + grow, margin + grow, fill)
        if len(hull) >= 3:
            draw.polygon([tuple(p) for p in hull], fill=fill)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull of 2D points (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, float).tolist()))
    if len(pts) < 3:
        return np.array(pts).reshape(-1, 2)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(reversed(pts)))
