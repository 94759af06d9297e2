"""Motion core: skeletons, clips, BVH, rotations, forward kinematics, features."""

from semgest.motion.bvh import load_bvh, save_bvh
from semgest.motion.motion import Motion
from semgest.motion.skeleton import Skeleton

__all__ = ["Motion", "Skeleton", "load_bvh", "save_bvh"]
