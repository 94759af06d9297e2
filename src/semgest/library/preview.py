"""Looking at gestures: a body view beside hand close-ups, so finger shapes can be read.

The body renderer draws hands a few pixels wide; a thumbs-up or a count of three only reads
in a close-up. ``hand_closeup`` projects one hand's finger chains orthographically, either
as the camera in front of the character sees it ("front") or looking at the back of the
hand ("palm"), and draws them with Pillow.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from semgest.motion.motion import Motion
from semgest.motion.rotations import quat_mul, yaw_quat
from semgest.render import render_frames
from semgest.render.output import save_png

FINGER_COLOURS = [(214, 64, 64), (235, 150, 40), (70, 160, 70), (60, 110, 200), (150, 80, 180)]
CHAINS = [[f"Finger{f}", f"Finger{f}1", f"Finger{f}2"] for f in range(5)]


def finger_chains(motion: Motion, frame: int, side: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """The wrist's global rotation ``[3, 3]`` and, per finger, wrist..tip points ``[5, 3]``."""
    glob, pos = motion.forward_kinematics()
    glob, pos = glob[frame], pos[frame]
    skel = motion.skeleton
    prefix = "Left" if side == "left" else "Right"
    wrist = skel.index(f"{prefix}Wrist")
    chains = []
    for names in CHAINS:
        joints = [skel.index(prefix + n) for n in names]
        last = joints[-1]
        tip = pos[last] + glob[last] @ skel.end_sites[last]
        chains.append(np.stack([pos[wrist], *pos[joints], tip]))
    return glob[wrist], chains


def _project(points: np.ndarray, wrist_rot: np.ndarray, view: str, side: str,
             yaw_deg: float = 0.0) -> np.ndarray:
    if view == "front":  # camera in front: the character's left is on the viewer's right
        return points[:, [0, 1]] * [1.0, -1.0]
    if view == "above":  # a little from above, as the camera of the body view (yawed)
        turn = _rotation_y(np.radians(yaw_deg))
        tilted = points @ (_rotation_x(np.radians(20.0)) @ turn).T
        return tilted[:, [0, 1]] * [1.0, -1.0]
    local = (points - points[0]) @ wrist_rot  # into the hand frame (fingers +-X, palm -Y)
    x = local[:, 0] if side == "left" else -local[:, 0]
    if view == "side":  # from the thumb side: fingers to the right, back of the hand up
        return np.stack([x, -local[:, 1]], 1)
    return np.stack([x, -local[:, 2]], 1)  # "palm": looking onto the back of the hand


def _rotation_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rotation_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def turned(motion: Motion, yaw_deg: float) -> Motion:
    """The motion with the whole character turned about the vertical (for a 3/4 view)."""
    out = motion.copy()
    yaw = yaw_quat(np.full(motion.num_frames, np.radians(yaw_deg)))
    out.rotations[:, 0] = quat_mul(yaw, out.rotations[:, 0])
    return out


def hand_closeup(motion: Motion, frame: int, side: str, *, view: str = "front",
                 size: int = 160, title: str | None = None, yaw_deg: float = 0.0) -> Image.Image:
    """One hand at ``frame`` drawn large: thumb red, index orange, middle green, ..."""
    wrist_rot, chains = finger_chains(motion, frame, side)
    flat = np.concatenate(chains)
    xy = _project(flat, wrist_rot, view, side, yaw_deg)
    centre = (xy.min(0) + xy.max(0)) / 2
    scale = 0.8 * size / 26.0  # a hand is ~20 cm long: a fixed scale keeps sizes comparable
    pixels = (xy - centre) * scale + size / 2
    image = Image.new("RGB", (size, size), (250, 250, 250))
    draw = ImageDraw.Draw(image)
    for f in range(5):
        chain = pixels[f * 5:(f + 1) * 5]
        draw.line([tuple(p) for p in chain[:2]], fill=(190, 190, 190), width=3)
        draw.line([tuple(p) for p in chain[1:]], fill=FINGER_COLOURS[f], width=5, joint="curve")
        tip = chain[-1]
        draw.ellipse([tip[0] - 3, tip[1] - 3, tip[0] + 3, tip[1] + 3], fill=FINGER_COLOURS[f])
    wrist = pixels[0]
    draw.ellipse([wrist[0] - 4, wrist[1] - 4, wrist[0] + 4, wrist[1] + 4], fill=(90, 90, 90))
    if title:
        draw.text((4, 2), title, fill=(30, 30, 30), font=ImageFont.load_default())
    return image


def preview_yaw(hands: Sequence[str]) -> float:
    """Turn the character away from its active hand, so arms reaching forward show; a
    two-handed gesture is seen from the front, where neither hand hides behind the body."""
    hands = list(hands)
    return 30.0 if hands == ["left"] else -30.0 if hands == ["right"] else 0.0


def gesture_strip(motion: Motion, frames: Sequence[int], names: Sequence[str],
                  hands: Sequence[str], *, tile: int = 260) -> Image.Image:
    """Per frame: the body in a 3/4 view, then a close-up of each active hand."""
    yaw = preview_yaw(hands)
    bodies = render_frames(turned(motion, yaw), list(frames), size=(tile, tile))
    rows = []
    for body, frame, name in zip(bodies, frames, names, strict=True):
        row = Image.new("RGB", (tile * (1 + len(hands)), tile), (255, 255, 255))
        row.paste(body, (0, 0))
        for k, side in enumerate(hands):
            close = hand_closeup(motion, frame, side, view="above", size=tile,
                                 title=f"{name} {side}", yaw_deg=yaw)
            row.paste(close, (tile * (1 + k), 0))
        rows.append(row)
    return _stack(rows, vertical=False)


def _stack(images: Sequence[Image.Image], vertical: bool, gap: int = 4) -> Image.Image:
    w = [im.width for im in images]
    h = [im.height for im in images]
    size = (max(w), sum(h) + gap * len(h)) if vertical else (sum(w) + gap * len(w), max(h))
    out = Image.new("RGB", size, (255, 255, 255))
    at = 0
    for im in images:
        out.paste(im, (0, at) if vertical else (at, 0))
        at += (im.height if vertical else im.width) + gap
    return out


def save_sheet(rows: Sequence[Image.Image], path: str | Path, title: str | None = None) -> Path:
    """Rows stacked vertically into one PNG, optionally with a title line per row."""
    sheet = _stack(rows, vertical=True)
    if title:
        ImageDraw.Draw(sheet).text((4, 2), title, fill=(0, 0, 0))
    return save_png(sheet, path)
