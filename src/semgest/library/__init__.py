"""The gesture library (paper Sec. 5.1): an inventory of semantic gestures and their clips.

``load_library()`` reads the shipped default library (our own authored gestures) or any
library folder; ``Library.motion(id, variant)`` gives a clip as Motion and
``Library.stroke(id, variant)`` its stroke in seconds. Authored gestures are keyframes
solved by IK (:mod:`semgest.library.authoring`) with named hand shapes
(:mod:`semgest.library.handshapes`).
"""

from semgest.library.authoring import AuthoredClip, Variation, phase_seconds, solve_clip
from semgest.library.commands import (
    build_library,
    list_text,
    render_gesture,
    render_library,
    show_text,
)
from semgest.library.handshapes import HAND_SHAPES, shape_rotations
from semgest.library.inventory import Clip, Gesture, Inventory, LibraryError
from semgest.library.library import Library, default_library_path, load_library

__all__ = [
    "HAND_SHAPES",
    "AuthoredClip",
    "Clip",
    "Gesture",
    "Inventory",
    "Library",
    "LibraryError",
    "Variation",
    "build_library",
    "default_library_path",
    "list_text",
    "load_library",
    "phase_seconds",
    "render_gesture",
    "render_library",
    "shape_rotations",
    "show_text",
    "solve_clip",
]
