"""A clean 3D view of a motion, rasterised on the CPU: frames, contact sheets, MP4 previews.

Bones are shaded capsules, the torso and palms rounded plates, sorted far to near and
drawn with Pillow on a supersampled canvas; a fixed perspective camera looks at the
character's front (it faces +Z), so its left hand appears on the viewer's right.
"""

from semgest.render.frames import FrameRenderer, render_frames
from semgest.render.sheet import even_frames, render_contact_sheet, render_frames_to_pngs
from semgest.render.video import render_video
from semgest.render.viewer import write_viewer

__all__ = [
    "FrameRenderer",
    "even_frames",
    "render_contact_sheet",
    "render_frames",
    "render_frames_to_pngs",
    "render_video",
    "write_viewer",
]
