"""Motion files by their suffix, and conversion between them.

=========  ====================================================  =========================
suffix     what                                                  read / write
=========  ====================================================  =========================
``.bvh``   any skeleton, cm (``units="m"`` for metres)           both
``.glb``   glTF 2.0: our skinned character + the animation, m    both
``.npz``   SMPL-X parameters (``poses``, ``trans``, metres)      both (written on SMPL-X)
``.fbx``   through Blender (the ``blender`` extra)               both
=========  ====================================================  =========================

Every reader returns a :class:`Motion` in centimetres, Y up, facing +Z.
"""

from __future__ import annotations

from pathlib import Path

from semgest.errors import MotionFormatError
from semgest.motion import fbx, gltf
from semgest.motion.bvh import load_bvh, save_bvh
from semgest.motion.motion import Motion
from semgest.motion.retarget import load_smplx_npz, to_default
from semgest.motion.rigs import RIG_NAMES, save_smplx_npz, to_rig

SUFFIXES = (".bvh", ".glb", ".npz", ".fbx")


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise MotionFormatError(
            f"unknown motion file type {path.suffix or '(none)'!r}; expected "
            + ", ".join(SUFFIXES), path)
    return suffix


def load_motion(path: str | Path, units: str = "cm") -> Motion:
    """A motion from any supported file (``units`` applies to BVH only)."""
    path = Path(path)
    suffix = _suffix(path)
    if suffix == ".bvh":
        return load_bvh(path, units=units)
    if suffix == ".npz":
        return load_smplx_npz(path)
    if suffix == ".glb":
        return gltf.load_glb(path)
    return fbx.load_fbx(path)


def save_motion(motion: Motion, path: str | Path, units: str = "cm") -> None:
    """Write ``motion`` by the suffix of ``path``; SMPL-X ``.npz`` retargets to SMPL-X."""
    path = Path(path)
    suffix = _suffix(path)
    if suffix == ".bvh":
        save_bvh(motion, path, units=units)
    elif suffix == ".glb":
        gltf.save_glb(motion, path)
    elif suffix == ".npz":
        save_smplx_npz(motion, path)  # retargets to SMPL-X itself
    else:
        fbx.save_fbx(motion, path)


def convert_motion(source: str | Path, target: str | Path, *, skeleton: str | None = None,
                   fps: float | None = None, units: str = "cm") -> Motion:
    """Read ``source``, retarget it to ``skeleton`` (a rig name) and/or resample it to
    ``fps``, write ``target``; returns what was written."""
    if skeleton is not None and skeleton not in RIG_NAMES:
        raise MotionFormatError(
            f"unknown skeleton {skeleton!r}; choose one of {', '.join(RIG_NAMES)}")
    if _suffix(Path(target)) == ".npz" and skeleton not in (None, "smplx"):
        raise MotionFormatError(f"an .npz output is SMPL-X parameters; --to-skeleton "
                                f"{skeleton} needs a .bvh, .glb or .fbx output", target)
    motion = load_motion(source)
    if skeleton == "default":
        motion = to_default(motion)
    elif skeleton is not None:
        motion = to_rig(motion, skeleton)
    if fps:
        motion = motion.resample(fps)
    save_motion(motion, target, units=units)
    return motion
