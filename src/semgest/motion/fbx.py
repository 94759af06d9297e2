"""FBX in and out through Blender (the ``bpy`` module from PyPI), in a subprocess.

Every Blender run is a child process (``sys.executable`` running ``blender_job.py``) with
a timeout, so that Blender's memory and crashes never reach the caller and importing
semgest never imports bpy.

Axes: Blender is Z up; its BVH, glTF and FBX importers map our Y-up, +Z-facing files onto
it as ``blender (X, Y, Z) = (x, -z, y) / 100`` (metres; our character faces -Y there, the
front view). FBX files are written Y up, in metres with ``UnitScaleFactor`` 100, which
Unity and Unreal both read as a character of its true height (175 cm by default).
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from semgest.errors import MotionFormatError, SemgestError
from semgest.io_utils import atomic_path
from semgest.motion.bvh import save_bvh
from semgest.motion.gltf import save_glb
from semgest.motion.motion import Motion
from semgest.motion.rotations import matrix_to_quat
from semgest.motion.skeleton import Skeleton
from semgest.motion.skeletons import JOINT_CHANNELS, ROOT_CHANNELS

# --no-deps: bpy pins numpy<2, which would break the rest of semgest; it runs on numpy 2.
BLENDER_HINT = 'FBX needs Blender as a Python module: pip install --no-deps "bpy==5.0.1"'
JOB_SCRIPT = Path(__file__).with_name("blender_job.py")
DEFAULT_TIMEOUT_S = 600.0

# Our axes (Y up, cm) from Blender's (Z up, m): ours = 100 * BLENDER_TO_OURS @ blender.
BLENDER_TO_OURS = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
CM_PER_BLENDER_UNIT = 100.0
# Bone translations within this of the rest offset are float32 noise, not animation.
TRANSLATION_TOLERANCE_CM = 0.01


@dataclass
class BlenderArmature:
    """What Blender made of a file: its main armature, in our axes and centimetres.

    ``heads`` ``[T, J, 3]`` are world joint positions per frame (``blender_heads`` the
    same in Blender's own axes and metres), ``rotations``
    ``[T, J, 3, 3]`` each bone's world rotation relative to its rest orientation,
    ``rest_heads`` ``[J, 3]`` and ``tails`` ``[J, 3]`` the rest pose. ``frame_range`` is
    Blender's (first, last) frame; ``object_scale`` the armature object's scale;
    ``mesh_height_cm`` the rest height of the meshes the armature deforms (0 without).
    Leaf bones' tails are Blender's guess (files store no bone length), so are the End
    Sites :func:`armature_to_motion` makes of them.
    """

    names: list[str]
    parents: np.ndarray
    rest_heads: np.ndarray
    tails: np.ndarray
    heads: np.ndarray
    blender_heads: np.ndarray
    rotations: np.ndarray
    fps: float
    frame_range: tuple[int, int]
    object_scale: np.ndarray
    mesh_count: int
    skinned_meshes: int
    mesh_height_cm: float

    @property
    def num_frames(self) -> int:
        return int(self.heads.shape[0])


def blender_available() -> bool:
    """Whether ``bpy`` can be imported (checked without importing it)."""
    return importlib.util.find_spec("bpy") is not None


def require_blender() -> None:
    if not blender_available():
        raise SemgestError(BLENDER_HINT + " (the module 'bpy' is not installed)")


# -- writing -------------------------------------------------------------------------------
def save_fbx(
    motion: Motion, path: str | Path, *, character: bool = True,
    timeout: float = DEFAULT_TIMEOUT_S,
) -> None:
    """Write ``motion`` as FBX, atomically: armature, baked animation at the motion's rate
    (one key per frame, from time 0), bone names kept, and with ``character`` our skinned
    mesh (taken over from our GLB; without it, the armature alone via BVH)."""
    require_blender()
    path = Path(path)
    with tempfile.TemporaryDirectory(prefix="semgest-fbx-") as tmp:
        source = Path(tmp) / ("motion.glb" if character else "motion.bvh")
        if character:
            save_glb(motion, source)
        else:
            save_bvh(motion, source)
        with atomic_path(path) as part:
            request = {"job": "export_fbx", "input": str(source), "output": str(part)}
            run_blender_job({**request, "fps": motion.fps, "bvh_scale": 0.01}, path, timeout)


# -- reading -------------------------------------------------------------------------------
def load_fbx(path: str | Path, timeout: float = DEFAULT_TIMEOUT_S) -> Motion:
    """Read the main armature's animation of an FBX file as a :class:`Motion` (cm, Y up).

    Bone names are kept as the file has them; ``semgest.motion.retarget.to_default``
    maps known rigs (Mixamo, UE5, ...) onto the default skeleton.
    """
    path = Path(path)
    if not path.is_file():
        raise MotionFormatError("file not found" if not path.exists() else "not a file", path)
    return armature_to_motion(read_in_blender(path, timeout=timeout), path)


def read_in_blender(
    path: str | Path, bvh_scale: float = 0.01, fps: float | None = None,
    timeout: float = DEFAULT_TIMEOUT_S,
) -> BlenderArmature:
    """Import a BVH, GLB or FBX file in Blender and read back its armature, every frame.

    ``bvh_scale`` is the BVH importer's scale (0.01 for a file in cm); ``fps`` the scene
    rate set before import (a BVH sets its own; glTF keys are placed at this rate).
    """
    require_blender()
    path = Path(path)
    with tempfile.TemporaryDirectory(prefix="semgest-blender-") as tmp:
        output = Path(tmp) / "armature.npz"
        request = {"job": "read_armature", "input": str(path.resolve()), "output": str(output)}
        run_blender_job({**request, "bvh_scale": bvh_scale, "fps": fps}, path, timeout)
        with np.load(output) as data:
            return _armature_from_arrays(data)


def _armature_from_arrays(data) -> BlenderArmature:
    rest, posed = data["rest"], data["posed"]
    rest_rot = _normalised(rest[:, :3, :3])
    posed_rot = _normalised(posed[..., :3, :3])
    relative = posed_rot @ np.swapaxes(rest_rot, -1, -2)
    axes = BLENDER_TO_OURS
    return BlenderArmature(
        names=[str(n) for n in data["names"]],
        parents=data["parents"].astype(np.int64),
        rest_heads=CM_PER_BLENDER_UNIT * rest[:, :3, 3] @ axes.T,
        tails=CM_PER_BLENDER_UNIT * data["tails"] @ axes.T,
        heads=CM_PER_BLENDER_UNIT * posed[..., :3, 3] @ axes.T,
        blender_heads=posed[..., :3, 3].copy(),
        rotations=axes @ relative @ axes.T,
        fps=_whole_rate(float(data["fps"])),
        frame_range=(int(data["frame_range"][0]), int(data["frame_range"][1])),
        object_scale=data["object_scale"].astype(np.float64),
        mesh_count=int(data["mesh_count"]),
        skinned_meshes=int(data["skinned_meshes"]),
        mesh_height_cm=CM_PER_BLENDER_UNIT * float(np.ptp(data["mesh_rest_bounds"][:, 2])),
    )


def _normalised(rotations: np.ndarray) -> np.ndarray:
    """Rotation parts of matrices that may carry a uniform scale (armature object scale)."""
    scale = np.linalg.norm(rotations[..., :, 0], axis=-1)[..., None, None]
    return rotations / np.where(scale > 0, scale, 1.0)


def _whole_rate(fps: float) -> float:
    """Blender stores the rate as float32 (30.0000036); snap it as the BVH reader does."""
    whole = round(fps)
    return float(whole) if whole >= 1 and abs(fps - whole) < 1e-3 else fps


def armature_to_motion(armature: BlenderArmature, path: str | Path = "<fbx>") -> Motion:
    """A :class:`Motion` whose forward kinematics reproduces the armature's joint heads.

    The rest pose becomes the skeleton (offsets between rest heads, identity rotations);
    each joint's local rotation is its world rotation relative to rest, taken relative to
    its parent's. Joints that move away from their parent (animated bone translations,
    as in BVH files with six channels per joint) get ``local_translations``.
    """
    if armature.num_frames == 0:
        raise MotionFormatError("the armature has no frames", path)
    parents = armature.parents
    offsets = armature.rest_heads.copy()
    offsets[1:] -= armature.rest_heads[parents[1:]]
    end_sites = {
        j: armature.tails[j] - armature.rest_heads[j]
        for j in range(len(parents))
        if j not in set(parents.tolist())
    }
    channels = [ROOT_CHANNELS] + [JOINT_CHANNELS] * (len(parents) - 1)
    skeleton = Skeleton(armature.names, parents, offsets, channels, end_sites)
    glob = armature.rotations
    local = glob.copy()
    local[:, 1:] = np.swapaxes(glob[:, parents[1:]], -1, -2) @ glob[:, 1:]
    rotations = matrix_to_quat(local)
    moved = _local_translations(armature)
    if np.abs(moved[:, 1:] - offsets[1:]).max(initial=0.0) < TRANSLATION_TOLERANCE_CM:
        moved = None
    return Motion(skeleton, armature.fps, armature.heads[:, 0].copy(), rotations, moved)


def _local_translations(armature: BlenderArmature) -> np.ndarray:
    """Each joint's head from its parent's, in the parent's rest-relative frame ``[T, J, 3]``."""
    parents = armature.parents
    heads, glob = armature.heads, armature.rotations
    out = heads.copy()
    step = heads[:, 1:] - heads[:, parents[1:]]
    out[:, 1:] = np.einsum("tjba,tjb->tja", glob[:, parents[1:]], step)
    return out


# -- the subprocess ------------------------------------------------------------------------
def run_blender_job(request: dict, path: str | Path, timeout: float = DEFAULT_TIMEOUT_S) -> None:
    """Run one Blender job in a child process; its failure becomes a :class:`SemgestError`
    naming ``path`` (the user's file) with Blender's own message."""
    with tempfile.TemporaryDirectory(prefix="semgest-job-") as tmp:
        request_file = Path(tmp) / "request.json"
        request_file.write_text(json.dumps(request), encoding="utf-8")
        try:
            done = subprocess.run(
                [sys.executable, str(JOB_SCRIPT), str(request_file)],
                capture_output=True,
                text=True,
                errors="replace",
                timeout=timeout,
                cwd=tmp,
            )
        except subprocess.TimeoutExpired:
            raise SemgestError(f"Blender did not finish within {timeout:g} s", path) from None
    if done.returncode != 0:
        raise SemgestError(_failure_message(done.returncode, done.stderr), path)


def _failure_message(returncode: int, stderr: str) -> str:
    """The job's own one-line message, else the last lines Blender printed."""
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    prefix = "semgest-blender-job: "
    ours = [line[len(prefix):] for line in lines if line.startswith(prefix)]
    if ours:
        return "Blender: " + ours[-1]
    if returncode < 0:
        return f"Blender crashed (signal {-returncode})"
    tail = " | ".join(lines[-3:]) or "no message"
    return f"Blender failed (exit code {returncode}): {tail[:500]}"
