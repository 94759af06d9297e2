"""Colours and proportions of the rendered character, in one place so the look is tunable."""

from __future__ import annotations

from dataclasses import dataclass

RGB = tuple[int, int, int]


@dataclass(frozen=True)
class Style:
    # Background: a soft vertical gradient with a floor grid that fades with distance.
    background_top: RGB = (248, 249, 251)
    background_bottom: RGB = (226, 230, 236)
    grid: RGB = (176, 184, 196)
    shadow_alpha: int = 46
    divider: RGB = (200, 205, 214)  # between compare panels

    # Body parts. Left and right limbs differ in hue so a viewer can tell them apart;
    # fingers get their own warm colour so hand shapes stand out against the arms.
    trunk: RGB = (128, 138, 154)
    head: RGB = (150, 158, 172)
    left: RGB = (66, 121, 196)
    right: RGB = (196, 84, 96)
    left_fingers: RGB = (240, 184, 64)
    right_fingers: RGB = (236, 160, 58)
    thumb: RGB = (228, 112, 46)
    palm_darkening: float = 0.86
    palm_heel: float = 0.33  # half-width of the palm at the wrist / knuckle spread

    # Shading: rim darkness, highlight strength, and how much nearer parts brighten.
    rim_factor: float = 0.42
    highlight_mix: float = 0.42
    depth_brightening: float = 0.16

    # Radii as fractions of the character's height (cm stays proportional on any rig).
    trunk_radius: float = 0.03
    neck_radius: float = 0.014
    limb_radius: float = 0.019
    limb_taper: float = 0.86
    finger_radius: float = 0.0034
    finger_taper: float = 0.9
    thumb_scale: float = 1.2
    torso_margin: float = 0.017
    pelvis_margin: float = 0.03
    rib_drop: float = 0.1  # chest corners below the arms' attachment / upper-chest length
    rib_inset: float = 0.25  # and how far in towards the spine they are drawn
    # The head: a capsule along the head's axis, over this span of it (0 = where it sits).
    head_length: float = 0.11
    head_width: float = 0.36  # radius / head length
    head_span: tuple[float, float] = (0.25, 0.62)
    head_radius_range: tuple[float, float] = (0.034, 0.055)

    # Outline widths in output pixels (scaled by the supersampling factor when drawn).
    rim_px: float = 1.3
    finger_rim_px: float = 0.9

    # Text.
    text: RGB = (40, 46, 56)
    label_fill: tuple[int, int, int, int] = (255, 255, 255, 200)
    caption_fill: tuple[int, int, int, int] = (24, 28, 36, 190)
    caption_text: RGB = (255, 255, 255)


DEFAULT_STYLE = Style()
