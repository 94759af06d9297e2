"""The script that Blender (the ``bpy`` module) runs for :mod:`semgest.motion.fbx`.

Run by path as ``python blender_job.py REQUEST.json`` in a subprocess of its own, so that
Blender's memory and any crash stay out of the caller. It imports only the standard
library, numpy and bpy (never semgest), reads one JSON request and does one job:

``export_fbx``
    import a BVH or GLB into an empty scene, export FBX (armature, meshes, baked
    animation) in metres with ``UnitScaleFactor`` 100, so that Unity and Unreal get the
    character at its true size.
``read_armature``
    import a BVH, GLB or FBX and write the armature's bones and their world-space
    posture at every frame to an ``.npz`` (Blender's axes, Z up, metres).

Failures end with one line ``semgest-blender-job: MESSAGE`` on stderr and exit code 2.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ERROR_PREFIX = "semgest-blender-job: "


class JobError(Exception):
    """A failure to report to the caller in one line."""


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(ERROR_PREFIX + "usage: blender_job.py REQUEST.json", file=sys.stderr)
        return 2
    try:
        request = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
        import bpy  # imported here so that a missing module is reported like any failure

        run_job(bpy, request)
    except JobError as exc:
        print(ERROR_PREFIX + str(exc), file=sys.stderr)
        return 2
    except Exception as exc:  # Blender operators raise RuntimeError with their report
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(ERROR_PREFIX + f"{type(exc).__name__}: {message}", file=sys.stderr)
        return 2
    return 0


def run_job(bpy, request: dict) -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = 1.0
    set_scene_fps(scene, float(request.get("fps") or 30.0))
    import_file(bpy, Path(request["input"]), float(request.get("bvh_scale", 0.01)))
    armature = main_armature(bpy)
    job = request["job"]
    if job == "export_fbx":
        # Exported key times are frame / fps: the first frame at 0 starts the clip at 0 s.
        start_animation_at(armature, 0)
        fit_frame_range(scene, armature)
        export_fbx(bpy, armature, Path(request["output"]))
    elif job == "read_armature":
        fit_frame_range(scene, armature)
        write_armature(bpy, armature, Path(request["output"]))
    else:
        raise JobError(f"unknown job {job!r}")


# -- scene set-up --------------------------------------------------------------------------
def set_scene_fps(scene, fps: float) -> None:
    """Blender keeps the rate as a whole number over a base: 29.97 = 30 / 1.001."""
    whole = max(1, round(fps))
    scene.render.fps = whole
    scene.render.fps_base = whole / fps


def scene_fps(scene) -> float:
    return scene.render.fps / scene.render.fps_base


def import_file(bpy, path: Path, bvh_scale: float) -> None:
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        # The importer maps the file's Y up / -Z forward onto Blender's Z up / -Y forward.
        bpy.ops.import_anim.bvh(
            filepath=str(path),
            global_scale=bvh_scale,
            frame_start=1,
            use_fps_scale=False,
            update_scene_fps=True,
            update_scene_duration=True,
            rotate_mode="NATIVE",
            axis_forward="-Z",
            axis_up="Y",
        )
    elif suffix in (".glb", ".gltf"):
        bpy.ops.import_scene.gltf(filepath=str(path))
    elif suffix == ".fbx":
        bpy.ops.import_scene.fbx(
            filepath=str(path), automatic_bone_orientation=False, ignore_leaf_bones=False
        )
    else:
        raise JobError(f"{path}: cannot import {suffix or 'a file without extension'}")


def main_armature(bpy):
    """The armature with the most bones (an FBX or glTF file may hold helpers too)."""
    armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    if not armatures:
        raise JobError("the file has no armature (skeleton)")
    return max(armatures, key=lambda o: len(o.data.bones))


def fit_frame_range(scene, armature) -> None:
    """The scene's frame range = the armature's action, so that exports bake all of it;
    one frame (the pose as it is) when the armature is not animated."""
    anim = armature.animation_data
    action = anim.action if anim else None
    if action is None:
        scene.frame_start = scene.frame_end = scene.frame_current
        return
    start, end = (round(f) for f in action.frame_range)
    scene.frame_start, scene.frame_end = start, max(start, end)


def start_animation_at(armature, first_frame: int) -> None:
    """Move every key of the armature's action so that its first frame is ``first_frame``."""
    from bpy_extras import anim_utils

    anim = armature.animation_data
    if anim is None or anim.action is None:
        return
    shift = first_frame - anim.action.frame_range[0]
    channelbag = anim_utils.action_get_channelbag_for_slot(anim.action, anim.action_slot)
    for curve in channelbag.fcurves if channelbag else ():
        points = curve.keyframe_points
        for attribute in ("co", "handle_left", "handle_right"):
            values = np.empty(2 * len(points), dtype=np.float32)
            points.foreach_get(attribute, values)
            values[0::2] += shift
            points.foreach_set(attribute, values)
        curve.update()


# -- jobs ----------------------------------------------------------------------------------
def export_fbx(bpy, armature, output: Path) -> None:
    """The armature and the meshes it deforms; helpers (the glTF importer's bone shape)
    stay out."""
    for obj in bpy.context.scene.objects:
        obj.select_set(obj == armature or deformed_by(obj, armature))
    bpy.ops.export_scene.fbx(
        filepath=str(output),
        use_selection=True,
        object_types={"ARMATURE", "MESH"},
        # Metres in the file, UnitScaleFactor 100: no 100x node scale in Unity or Unreal.
        apply_unit_scale=True,
        apply_scale_options="FBX_SCALE_ALL",
        global_scale=1.0,
        axis_forward="-Z",
        axis_up="Y",
        add_leaf_bones=False,  # keeps the bone count and names as they are
        use_armature_deform_only=False,
        bake_anim=True,
        bake_anim_use_all_bones=True,
        bake_anim_use_nla_strips=False,
        bake_anim_use_all_actions=False,
        bake_anim_force_startend_keying=True,
        bake_anim_step=1.0,
        bake_anim_simplify_factor=0.0,  # every frame as it is
        path_mode="COPY",
        embed_textures=True,
    )
    if not output.is_file():
        raise JobError("Blender's FBX exporter wrote no file")


def write_armature(bpy, armature, output: Path) -> None:
    """Bones in parent-first order with their rest pose and per-frame world matrices."""
    scene = bpy.context.scene
    bones = parent_first(list(armature.data.bones))
    names = [b.name for b in bones]
    index = {name: i for i, name in enumerate(names)}
    parents = [index[b.parent.name] if b.parent else -1 for b in bones]
    world = np.array(armature.matrix_world)
    rest = np.stack([world @ np.array(b.matrix_local) for b in bones])
    tails = np.stack([world[:3, :3] @ np.array(b.tail_local) + world[:3, 3] for b in bones])
    pose_bones = [armature.pose.bones[n] for n in names]
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    posed = np.empty((len(frames), len(bones), 4, 4))
    for t, frame in enumerate(frames):
        scene.frame_set(frame)
        for j, pb in enumerate(pose_bones):
            posed[t, j] = world @ np.array(pb.matrix)
    meshes = [o for o in scene.objects if o.type == "MESH"]
    skinned = [o for o in meshes if deformed_by(o, armature)]
    np.savez(
        output,
        names=np.array(names),
        parents=np.array(parents, dtype=np.int64),
        rest=rest,
        tails=tails,
        posed=posed,
        fps=np.array(scene_fps(scene)),
        frame_range=np.array([scene.frame_start, scene.frame_end]),
        object_scale=np.array(armature.scale),
        mesh_count=np.array(len(meshes)),
        skinned_meshes=np.array(len(skinned)),
        mesh_rest_bounds=rest_bounds(skinned),
        armature_count=np.array(sum(1 for o in scene.objects if o.type == "ARMATURE")),
    )


def deformed_by(obj, armature) -> bool:
    return obj.type == "MESH" and obj.find_armature() == armature


def rest_bounds(meshes: list) -> np.ndarray:
    """World-space (min, max) ``[2, 3]`` of the undeformed vertices; zeros without meshes."""
    points = []
    for mesh in meshes:
        co = np.empty(3 * len(mesh.data.vertices))
        mesh.data.vertices.foreach_get("co", co)
        world = np.array(mesh.matrix_world)
        points.append(co.reshape(-1, 3) @ world[:3, :3].T + world[:3, 3])
    if not points:
        return np.zeros((2, 3))
    stacked = np.concatenate(points)
    return np.stack([stacked.min(axis=0), stacked.max(axis=0)])


def parent_first(bones: list) -> list:
    """Depth-first from the root bones, keeping Blender's order among siblings."""
    roots = [b for b in bones if b.parent is None]
    if not roots:
        raise JobError("the armature has no bones")
    if len(roots) != 1:
        listed = ", ".join(b.name for b in roots[:5])
        raise JobError(f"the armature has {len(roots)} root bones ({listed}), expected one")
    ordered, stack = [], roots
    while stack:
        bone = stack.pop()
        ordered.append(bone)
        stack.extend(reversed(list(bone.children)))
    return ordered


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
