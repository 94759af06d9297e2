"""A fixed perspective camera in front of the character, fitted once to a whole clip."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from semgest.errors import SemgestError

# Fractions of the image kept free around the character: room for the title and labels
# at the top and for captions at the bottom.
MARGINS = {"left": 0.07, "right": 0.07, "top": 0.11, "bottom": 0.13}
ELEVATION_DEG = 8.0  # looking slightly down, so the floor reads as a floor
DISTANCE_PER_EXTENT = 2.6  # camera distance / framed extent: mild, natural perspective
VIEWS = ("upper", "full")


@dataclass(frozen=True)
class Camera:
    position: np.ndarray  # [3] world cm
    axes: np.ndarray  # [3, 3] rows: right, up, forward (world directions)
    focal: float  # pixels
    center: tuple[float, float]  # principal point, pixels
    size: tuple[int, int]  # (width, height) pixels

    def depth_and_plane(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera-space depth ``[...]`` and normalised image-plane coordinates ``[..., 2]``."""
        cam = (np.asarray(points) - self.position) @ self.axes.T
        depth = np.maximum(cam[..., 2], 1e-6)
        return depth, cam[..., :2] / depth[..., None]

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates ``[..., 2]`` (x right, y down) and depth ``[...]`` in cm."""
        depth, plane = self.depth_and_plane(points)
        px = np.empty_like(plane)
        px[..., 0] = self.center[0] + self.focal * plane[..., 0]
        px[..., 1] = self.center[1] - self.focal * plane[..., 1]
        return px, depth

    def scaled(self, factor: float) -> Camera:
        """The same view on an image ``factor`` times larger (for supersampling)."""
        return replace(
            self,
            focal=self.focal * factor,
            center=(self.center[0] * factor, self.center[1] * factor),
            size=(round(self.size[0] * factor), round(self.size[1] * factor)),
        )


def look_at(target: np.ndarray, distance: float, elevation_deg: float) -> tuple[np.ndarray, ...]:
    """Camera position and axes on the +Z side of ``target``: it sees the character's front."""
    el = np.radians(elevation_deg)
    position = np.asarray(target, float) + distance * np.array([0.0, np.sin(el), np.cos(el)])
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return position, np.stack([right, up, forward])


def fit_camera(points: np.ndarray, size: tuple[int, int]) -> Camera:
    """The camera that shows every point of ``points`` ``[N, 3]`` inside the margins."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) == 0:
        raise SemgestError("nothing to frame: the motion has no finite joint positions")
    lo, hi = points.min(axis=0), points.max(axis=0)
    extent = max(float(np.max(hi - lo)), 1.0)
    target = (lo + hi) / 2
    position, axes = look_at(target, DISTANCE_PER_EXTENT * extent + (hi[2] - lo[2]) / 2,
                             ELEVATION_DEG)
    probe = Camera(position, axes, 1.0, (0.0, 0.0), size)
    _, plane = probe.depth_and_plane(points)
    return _fit_plane(probe, plane, size)


def _fit_plane(probe: Camera, plane: np.ndarray, size: tuple[int, int]) -> Camera:
    """Scale and shift the image plane so the framed points fill the free area."""
    width, height = size
    x0, x1 = MARGINS["left"] * width, (1 - MARGINS["right"]) * width
    y0, y1 = MARGINS["top"] * height, (1 - MARGINS["bottom"]) * height
    (a0, b0), (a1, b1) = plane.min(axis=0), plane.max(axis=0)
    focal = min((x1 - x0) / max(a1 - a0, 1e-9), (y1 - y0) / max(b1 - b0, 1e-9))
    center = ((x0 + x1) / 2 - focal * (a0 + a1) / 2, (y0 + y1) / 2 + focal * (b0 + b1) / 2)
    return replace(probe, focal=float(focal), center=center)


def check_view(view: str) -> str:
    if view not in VIEWS:
        raise SemgestError(f"unknown view {view!r}; choose one of {', '.join(VIEWS)}")
    return view
