"""Rendering motion frames to images: one panel per motion, overlays on the composite."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from PIL import Image, ImageDraw

from semgest.errors import SemgestError
from semgest.motion.motion import Motion
from semgest.render.camera import Camera, check_view, fit_camera
from semgest.render.figure import Figure, build_figure
from semgest.render.overlay import (
    Caption,
    active_captions,
    check_captions,
    draw_captions,
    draw_label,
    draw_title,
)
from semgest.render.raster import SUPERSAMPLE, background, render_figure
from semgest.render.style import DEFAULT_STYLE, Style

DEFAULT_LABELS = ("motion", "compare")


@dataclass
class Panel:
    """One motion with its figure, fixed camera and pre-drawn background."""

    motion: Motion
    figure: Figure
    camera: Camera  # at supersampled resolution
    reference_depth: float
    floor_y: float | None  # None: no floor drawn (upper-body view)
    base: Image.Image  # background at supersampled resolution
    base_small: Image.Image  # the same at output resolution
    style: Style

    def frame_at(self, time_s: float) -> int:
        """The frame shown at ``time_s``; the last one is held past the end."""
        return int(np.clip(round(time_s * self.motion.fps), 0, self.motion.num_frames - 1))

    def draw(self, frame: int) -> Image.Image:
        return render_figure(self.base, self.base_small, self.figure, frame, self.camera,
                             self.reference_depth, self.floor_y, self.style)


def make_panel(motion: Motion, size: tuple[int, int], view: str,
               style: Style = DEFAULT_STYLE, camera: Camera | None = None,
               figure: Figure | None = None) -> Panel:
    """``camera`` (at output resolution): a given one instead of one fitted to the motion."""
    if motion.num_frames == 0:
        raise SemgestError("the motion has no frames to render")
    fig = figure if figure is not None else build_figure(motion, style)
    camera = (camera or fit_camera(_framed_points(fig, view), size)).scaled(SUPERSAMPLE)
    floor_y = float(np.nanmin(fig.points[:, fig.body, 1])) if view == "full" else None
    centre = np.nanmean(fig.points[:, fig.pelvis], axis=0)
    reference = float(np.mean(camera.depth_and_plane(fig.points)[0]))
    base = background(camera, floor_y, centre, fig.height, style)
    return Panel(motion, fig, camera, reference, floor_y, base, base.reduce(SUPERSAMPLE), style)


def _framed_points(fig: Figure, view: str) -> np.ndarray:
    """The points the camera must show over the clip: all, or all but the legs.

    A rig whose "legs" are most of it (no recognisable upper body) is shown whole.
    """
    every = fig.points[:, fig.body].reshape(-1, 3)
    if view == "full":
        return every
    upper = fig.points[:, fig.body & ~fig.legs].reshape(-1, 3)
    span = np.ptp(every[:, 1]) if len(every) else 0.0
    return upper if len(upper) and np.ptp(upper[:, 1]) > 0.3 * span else every


def _framing_centre(points: np.ndarray) -> np.ndarray:
    """The middle of the framed points' box on the ground, at the floor's height."""
    lo, hi = np.nanmin(points, axis=0), np.nanmax(points, axis=0)
    return np.array([(lo[0] + hi[0]) / 2, 0.0, (lo[2] + hi[2]) / 2])


def side_by_side_panels(motions: Sequence[Motion], size: tuple[int, int], view: str,
                        style: Style = DEFAULT_STYLE) -> list[Panel]:
    """One panel per motion, all through the same camera (each centred on its own motion
    across the ground): a character drawn taller is taller."""
    figures = [build_figure(m, style) for m in motions if m.num_frames > 0]
    if len(figures) != len(motions):
        raise SemgestError("the motion has no frames to render")
    framed = [_framed_points(f, view) for f in figures]
    centres = [_framing_centre(p) for p in framed]
    shared = fit_camera(np.concatenate([p - c for p, c in zip(framed, centres, strict=True)]),
                        size)
    return [make_panel(m, size, view, style, replace(shared, position=shared.position + c), f)
            for m, f, c in zip(motions, figures, centres, strict=True)]


class FrameRenderer:
    """Renders frames of a motion, optionally beside a second one, with text overlays."""

    def __init__(
        self,
        motion: Motion,
        *,
        compare: Motion | None = None,
        captions: Sequence[Caption] | None = None,
        size: tuple[int, int] = (640, 640),
        view: str = "upper",
        title: str | None = None,
        labels: Sequence[str] | None = None,
        style: Style = DEFAULT_STYLE,
    ) -> None:
        size = check_size(size)
        check_view(view)
        self.motion = motion
        self.panels = ([make_panel(motion, size, view, style)] if compare is None
                       else side_by_side_panels([motion, compare], size, view, style))
        self.captions = check_captions(captions)
        self.title = title
        self.labels = _labels(labels, len(self.panels))
        self.size = size
        self.style = style

    @property
    def num_frames(self) -> int:
        return self.motion.num_frames

    @property
    def fps(self) -> float:
        return self.motion.fps

    @property
    def image_size(self) -> tuple[int, int]:
        return self.size[0] * len(self.panels), self.size[1]

    def render(self, frame: int) -> Image.Image:
        check_frame(frame, self.num_frames)
        time_s = frame / self.fps
        image = Image.new("RGB", self.image_size)
        for k, panel in enumerate(self.panels):
            index = frame if k == 0 else panel.frame_at(time_s)
            image.paste(panel.draw(index), (k * self.size[0], 0))
        _dividers(image, len(self.panels), self.size[0], self.style)
        self._overlay(image, time_s)
        return image

    def _overlay(self, image: Image.Image, time_s: float) -> None:
        top = draw_title(image, self.title, self.style) if self.title else 0
        for k, label in enumerate(self.labels):
            if label:
                draw_label(image, label, k * self.size[0], top, self.style)
        draw_captions(image, active_captions(self.captions, time_s), self.style)


def _dividers(image: Image.Image, panels: int, width: int, style: Style) -> None:
    draw = ImageDraw.Draw(image)
    for k in range(1, panels):
        draw.line([(k * width, 0), (k * width, image.height)], fill=style.divider, width=2)


def render_frames(
    motion: Motion,
    frames: Sequence[int],
    *,
    compare: Motion | None = None,
    captions: Sequence[Caption] | None = None,
    size: tuple[int, int] = (640, 640),
    view: str = "upper",
    title: str | None = None,
    labels: Sequence[str] | None = None,
) -> list[Image.Image]:
    """RGB images of the given frames; ``compare`` adds a second panel on the right.

    The camera is fitted to the whole clip, so frames rendered separately line up.
    ``view`` is "upper" (hips to head, hands included) or "full" (feet and floor too).
    ``captions`` are (start_s, end_s, text) drawn while active; ``labels`` name the panels.
    """
    renderer = FrameRenderer(motion, compare=compare, captions=captions, size=size, view=view,
                             title=title, labels=labels)
    return [renderer.render(int(f)) for f in frames]


# -- argument checks ------------------------------------------------------------------------
def check_size(size: Sequence[int]) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise SemgestError(f"image size must be (width, height), got {size!r}") from None
    if width < 32 or height < 32 or width > 8192 or height > 8192:
        raise SemgestError(f"image size {width}x{height} is outside 32..8192 pixels")
    return width, height


def check_frame(frame: int, num_frames: int) -> None:
    if not 0 <= frame < num_frames:
        raise SemgestError(f"frame {frame} is outside the motion's frames 0..{num_frames - 1}")


def _labels(labels: Sequence[str] | None, panels: int) -> list[str]:
    if labels is None:
        return list(DEFAULT_LABELS) if panels > 1 else []
    labels = [str(s) for s in labels]
    if len(labels) > panels:
        raise SemgestError(f"{len(labels)} labels given for {panels} panel(s)")
    return labels
