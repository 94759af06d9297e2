"""Known skeletons: our default skeleton, an SMPL-X rest template, joint-name maps, detection.

The default skeleton has exactly the SeG joint names and hierarchy (so SeG clips map by
identity) but rest offsets of our own: an adult of about 175 cm in a T-pose, Y up, facing
+Z, the character's left hand at +X, palms down, Finger0 the thumb, centimetres.

A joint map is a dict ``{default joint name: source joint name}``. Default joints missing
from a map (e.g. all fingers for Bandai) get a neutral pose when retargeting.
"""

from __future__ import annotations

import numpy as np

from semgest.errors import SemgestError
from semgest.motion.rotations import axis_angle_to_quat
from semgest.motion.skeleton import Skeleton

ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
JOINT_CHANNELS = ("Zrotation", "Xrotation", "Yrotation")

# -- the default skeleton (cm) ------------------------------------------------------------
# (name, parent, offset from the parent). Left side only; the right side is its mirror.
_SPINE = [
    ("Hips", None, (0.0, 95.0, 0.0)),
    ("Chest", "Hips", (0.0, 10.0, 0.0)),
    ("Chest2", "Chest", (0.0, 22.0, 0.0)),
    ("Neck", "Chest2", (0.0, 22.0, 0.0)),
    ("Head", "Neck", (0.0, 10.0, 2.0)),
]
_LEFT_ARM = [
    ("LeftCollar", "Chest2", (3.0, 18.0, 0.0)),
    ("LeftShoulder", "LeftCollar", (14.0, 0.0, 0.0)),
    ("LeftElbow", "LeftShoulder", (28.0, 0.0, 0.0)),
    ("LeftWrist", "LeftElbow", (26.0, 0.0, 0.0)),
]
# Per finger (0 = thumb ... 4 = little): base offset from the wrist, then the two segments
# and the tip (End Site). The thumb points forward-out and sits a little below the palm.
_LEFT_FINGERS = {
    0: [(2.5, -1.0, 2.5), (3.0, 0.0, 1.8), (2.6, 0.0, 1.2), (2.2, 0.0, 0.8)],
    1: [(9.5, 0.0, 2.6), (4.2, 0.0, 0.0), (2.5, 0.0, 0.0), (2.2, 0.0, 0.0)],
    2: [(9.8, 0.0, 0.6), (4.6, 0.0, 0.0), (2.8, 0.0, 0.0), (2.4, 0.0, 0.0)],
    3: [(9.3, 0.0, -1.4), (4.2, 0.0, 0.0), (2.6, 0.0, 0.0), (2.2, 0.0, 0.0)],
    4: [(8.6, 0.0, -3.2), (3.4, 0.0, 0.0), (2.0, 0.0, 0.0), (1.9, 0.0, 0.0)],
}
_LEFT_LEG = [
    ("LeftHip", "Hips", (9.0, -3.0, 0.0)),
    ("LeftKnee", "LeftHip", (0.0, -42.0, 0.0)),
    ("LeftAnkle", "LeftKnee", (0.0, -42.0, 0.0)),
    ("LeftToe", "LeftAnkle", (0.0, -7.0, 12.0)),
]
_HEAD_TOP = (0.0, 16.0, 0.0)
_TOE_TIP = (0.0, 0.0, 5.0)


def _left_hand_joints() -> tuple[list[tuple], dict[str, tuple]]:
    joints, tips = [], {}
    for f, (base, seg1, seg2, tip) in _LEFT_FINGERS.items():
        names = [f"LeftFinger{f}", f"LeftFinger{f}1", f"LeftFinger{f}2"]
        joints += [
            (names[0], "LeftWrist", base),
            (names[1], names[0], seg1),
            (names[2], names[1], seg2),
        ]
        tips[names[2]] = tip
    return joints, tips


def _mirror(joints: list[tuple]) -> list[tuple]:
    def name(n):
        return None if n is None else n.replace("Left", "Right")

    return [(name(n), name(p), (-o[0], o[1], o[2])) for n, p, o in joints]


def _build(joints: list[tuple], tips: dict[str, tuple], root_channels, channels) -> Skeleton:
    names = [n for n, _, _ in joints]
    index = {n: i for i, n in enumerate(names)}
    parents = [-1 if p is None else index[p] for _, p, _ in joints]
    offsets = [o for _, _, o in joints]
    chans = [root_channels] + [channels] * (len(names) - 1)
    ends = {index[n]: np.array(t, dtype=float) for n, t in tips.items()}
    return Skeleton(names, parents, offsets, chans, ends)


def _default_template() -> Skeleton:
    hand, tips = _left_hand_joints()
    left_arm = _LEFT_ARM + hand
    tips = {**tips, "Head": _HEAD_TOP, "LeftToe": _TOE_TIP}
    tips |= {n.replace("Left", "Right"): (-t[0], t[1], t[2]) for n, t in tips.items()}
    joints = _SPINE + left_arm + _mirror(left_arm) + _LEFT_LEG + _mirror(_LEFT_LEG)
    return _build(joints, tips, ROOT_CHANNELS, JOINT_CHANNELS)


_DEFAULT = _default_template()
DEFAULT_JOINTS: tuple[str, ...] = tuple(_DEFAULT.names)


def default_skeleton() -> Skeleton:
    """Our default skeleton: SeG joint names and hierarchy, our own T-pose offsets (cm)."""
    return _DEFAULT.copy()


# -- the neutral pose for joints a source does not have ------------------------------------
# A relaxed hand: fingers slightly curled, more towards the little finger, thumb a little
# towards the palm. Rotation vectors in degrees, local, for the left hand of the default
# skeleton (fingers along +X, palm down: curling is a rotation about -Z).
_THUMB_AXIS = np.array([1.0, 0.0, -1.0]) / np.sqrt(2.0)
RELAXED_LEFT_HAND_DEG: dict[str, tuple[float, float, float]] = {
    "LeftFinger0": tuple(10.0 * _THUMB_AXIS),
    "LeftFinger01": tuple(10.0 * _THUMB_AXIS),
    "LeftFinger02": tuple(8.0 * _THUMB_AXIS),
    **{
        f"LeftFinger{f}{seg}": (0.0, 0.0, -curl)
        for f, curls in {1: (12, 18, 10), 2: (15, 22, 12), 3: (18, 25, 14), 4: (22, 28, 16)}.items()
        for seg, curl in zip(("", "1", "2"), curls, strict=True)
    },
}


def _mirrored_rotvec(v: tuple[float, float, float]) -> tuple[float, float, float]:
    # Mirroring through the YZ plane keeps the x component of a rotation vector and flips
    # the other two.
    return (v[0], -v[1], -v[2])


RELAXED_HAND_DEG: dict[str, tuple[float, float, float]] = {
    **RELAXED_LEFT_HAND_DEG,
    **{n.replace("Left", "Right"): _mirrored_rotvec(v) for n, v in RELAXED_LEFT_HAND_DEG.items()},
}


def neutral_pose(skeleton: Skeleton) -> np.ndarray:
    """Local rotations ``[J, 4]``: identity, except the relaxed hand on joints named for it."""
    quats = np.zeros((len(skeleton), 4))
    quats[:, 3] = 1.0
    for name, rotvec in RELAXED_HAND_DEG.items():
        j = skeleton.get(name)
        if j is not None:
            quats[j] = axis_angle_to_quat(np.radians(rotvec))
    return quats


# -- SMPL-X rest template (metres) ---------------------------------------------------------
SMPLX_JOINTS: tuple[str, ...] = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
    "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar",
    "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "jaw", "left_eye_smplhf", "right_eye_smplhf",
    *[f"left_{f}{k}" for f in ("index", "middle", "pinky", "ring", "thumb") for k in (1, 2, 3)],
    *[f"right_{f}{k}" for f in ("index", "middle", "pinky", "ring", "thumb") for k in (1, 2, 3)],
)  # fmt: skip
SMPLX_PARENTS: tuple[int, ...] = (
    -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15,
    20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 20, 37, 38,
    21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53,
)  # fmt: skip

# SMPL-X places the pelvis of a standing body at ``trans + SMPLX_PELVIS`` (the template's
# pelvis joint). Our approximation, chosen so that BEAT2's feet touch the floor.
SMPLX_PELVIS = np.array([0.0, -0.35, 0.0])

# Approximate rest positions relative to the pelvis, left side (metres): our own rough
# human proportions in SMPL-X's T-pose (arms out, palms down, legs slightly apart).
_SMPLX_LEFT_BODY = {
    "left_hip": (0.06, -0.085, -0.01),
    "left_knee": (0.11, -0.46, 0.0),
    "left_ankle": (0.09, -0.87, -0.035),
    "left_foot": (0.12, -0.93, 0.09),
    "left_collar": (0.07, 0.42, -0.005),
    "left_shoulder": (0.175, 0.45, -0.02),
    "left_elbow": (0.43, 0.44, -0.035),
    "left_wrist": (0.68, 0.445, -0.035),
    "left_eye_smplhf": (0.03, 0.655, 0.09),
}
_SMPLX_MIDDLE = {
    "pelvis": (0.0, 0.0, 0.0),
    "spine1": (0.0, 0.105, -0.02),
    "spine2": (0.0, 0.235, -0.005),
    "spine3": (0.0, 0.29, 0.015),
    "neck": (0.0, 0.515, -0.02),
    "head": (0.0, 0.59, 0.03),
    "jaw": (0.0, 0.56, 0.07),
}
# Finger joints relative to the left wrist: knuckle, then the two segments.
_SMPLX_LEFT_FINGERS = {
    "thumb": [(0.025, -0.015, 0.025), (0.025, -0.005, 0.018), (0.022, -0.004, 0.012)],
    "index": [(0.09, -0.005, 0.025), (0.035, -0.002, 0.0), (0.022, -0.002, 0.0)],
    "middle": [(0.095, -0.005, 0.0), (0.035, -0.002, 0.0), (0.024, -0.002, 0.0)],
    "ring": [(0.088, -0.008, -0.02), (0.03, -0.002, 0.0), (0.023, -0.002, 0.0)],
    "pinky": [(0.075, -0.01, -0.04), (0.022, -0.002, 0.0), (0.018, -0.002, 0.0)],
}
_SMPLX_FINGER_TIP = 0.02
_SMPLX_HEAD_TOP = (0.0, 0.2, 0.0)
_SMPLX_TOE_TIP = (0.0, -0.01, 0.06)


def _smplx_rest_positions() -> dict[str, np.ndarray]:
    pos = {n: np.array(p) for n, p in _SMPLX_MIDDLE.items()}
    for name, p in _SMPLX_LEFT_BODY.items():
        pos[name] = np.array(p)
    wrist = pos["left_wrist"]
    for finger, segments in _SMPLX_LEFT_FINGERS.items():
        at = wrist.copy()
        for k, seg in enumerate(segments, start=1):
            at = at + np.array(seg)
            pos[f"left_{finger}{k}"] = at
    for name in [n for n in pos if n.startswith("left_")]:
        pos["right_" + name[5:]] = pos[name] * np.array([-1.0, 1.0, 1.0])
    return pos


def _smplx_template() -> Skeleton:
    pos = _smplx_rest_positions()
    glob = np.stack([pos[n] for n in SMPLX_JOINTS])
    parents = np.array(SMPLX_PARENTS)
    offsets = glob - np.where(parents[:, None] >= 0, glob[parents], 0.0)
    offsets[0] = SMPLX_PELVIS
    ends = {"head": np.array(_SMPLX_HEAD_TOP)}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        ends[f"{side}_foot"] = np.array(_SMPLX_TOE_TIP) * [sign, 1.0, 1.0]
        for finger in _SMPLX_LEFT_FINGERS:
            ends[f"{side}_{finger}3"] = _finger_tip(pos, f"{side}_{finger}")
    index = {n: i for i, n in enumerate(SMPLX_JOINTS)}
    channels = [ROOT_CHANNELS] + [JOINT_CHANNELS] * (len(SMPLX_JOINTS) - 1)
    end_sites = {index[n]: e for n, e in ends.items()}
    return Skeleton(list(SMPLX_JOINTS), parents, offsets, channels, end_sites)


def _finger_tip(pos: dict[str, np.ndarray], finger: str) -> np.ndarray:
    """The last segment continued by a fixed length: where the finger tip is."""
    last = pos[f"{finger}3"] - pos[f"{finger}2"]
    return _SMPLX_FINGER_TIP * last / np.linalg.norm(last)


_SMPLX = _smplx_template()


def smplx_skeleton() -> Skeleton:
    """Our approximate SMPL-X rest skeleton (55 joints, metres, T-pose, Y up, facing +Z).

    Real SMPL-X joint positions depend on the body model file and the shape ``betas``,
    which we neither have nor need: retargeting only uses rest bone directions and the
    leg length, and these are close enough for any adult body shape.
    """
    return _SMPLX.copy()


# -- joint-name maps to the default skeleton -----------------------------------------------
_SIDES = ("Left", "Right")
_FINGER_WORDS = ("Thumb", "Index", "Middle", "Ring", "Pinky")


def _identity_map() -> dict[str, str]:
    return {n: n for n in DEFAULT_JOINTS}


def _mixamo_like_map() -> dict[str, str]:
    """BEAT and ZEGGS: Mixamo-style names, four spine joints, three segments per finger."""
    out = {"Hips": "Hips", "Chest": "Spine1", "Chest2": "Spine3", "Neck": "Neck", "Head": "Head"}
    for side in _SIDES:
        out |= {
            f"{side}Collar": f"{side}Shoulder",
            f"{side}Shoulder": f"{side}Arm",
            f"{side}Elbow": f"{side}ForeArm",
            f"{side}Wrist": f"{side}Hand",
            f"{side}Hip": f"{side}UpLeg",
            f"{side}Knee": f"{side}Leg",
            f"{side}Ankle": f"{side}Foot",
            f"{side}Toe": f"{side}ToeBase",
        }
        for f, word in enumerate(_FINGER_WORDS):
            for k, seg in enumerate(("", "1", "2"), start=1):
                out[f"{side}Finger{f}{seg}"] = f"{side}Hand{word}{k}"
    return out


def _bandai_map() -> dict[str, str]:
    out = {"Hips": "Hips", "Chest": "Spine", "Chest2": "Chest", "Neck": "Neck", "Head": "Head"}
    for side in _SIDES:
        s = side[0]
        out |= {
            f"{side}Collar": f"Shoulder_{s}",
            f"{side}Shoulder": f"UpperArm_{s}",
            f"{side}Elbow": f"LowerArm_{s}",
            f"{side}Wrist": f"Hand_{s}",
            f"{side}Hip": f"UpperLeg_{s}",
            f"{side}Knee": f"LowerLeg_{s}",
            f"{side}Ankle": f"Foot_{s}",
            f"{side}Toe": f"Toes_{s}",
        }
    return out


def _smplx_map() -> dict[str, str]:
    out = {"Hips": "pelvis", "Chest": "spine1", "Chest2": "spine3", "Neck": "neck", "Head": "head"}
    for side in _SIDES:
        s = side.lower()
        out |= {
            f"{side}Collar": f"{s}_collar",
            f"{side}Shoulder": f"{s}_shoulder",
            f"{side}Elbow": f"{s}_elbow",
            f"{side}Wrist": f"{s}_wrist",
            f"{side}Hip": f"{s}_hip",
            f"{side}Knee": f"{s}_knee",
            f"{side}Ankle": f"{s}_ankle",
            f"{side}Toe": f"{s}_foot",
        }
        for f, word in enumerate(_FINGER_WORDS):
            for k, seg in enumerate(("", "1", "2"), start=1):
                out[f"{side}Finger{f}{seg}"] = f"{s}_{word.lower()}{k}"
    return out


# -- standard rigs: Mixamo, the UE5 Mannequin, Unity Humanoid -------------------------------
# A rig table lists (rig joint, parent, the default joint it stands for) in topological
# order; None marks a helper joint of the standard that the default skeleton lacks (extra
# spine and neck joints, metacarpals), which retargeting holds at a neutral pose. Names and
# hierarchy follow each standard (public interfaces); semgest.motion.rigs builds skeletons
# from these tables with our default proportions.
RigTable = list[tuple[str, str | None, str | None]]
MIXAMO_PREFIX = "mixamorig:"
_FINGER_SEGMENTS = ("", "1", "2")  # default joints Finger{f}, Finger{f}1, Finger{f}2


def _chain(names: list[str], parent: str | None, defaults: list[str | None]) -> RigTable:
    """Joints ``names`` each the child of the one before, the first a child of ``parent``."""
    return list(zip(names, [parent, *names[:-1]], defaults, strict=True))


def _finger_defaults(side: str, finger: int) -> list[str | None]:
    return [f"{side}Finger{finger}{seg}" for seg in _FINGER_SEGMENTS]


_LIMB_JOINTS = {
    "arm": ("Collar", "Shoulder", "Elbow", "Wrist"),
    "leg": ("Hip", "Knee", "Ankle", "Toe"),
}


def _limb_defaults(side: str, limb: str) -> list[str | None]:
    return [side + j for j in _LIMB_JOINTS[limb]]


def _mixamo_table() -> RigTable:
    p = MIXAMO_PREFIX
    spine = ["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head"]
    rows = _chain([p + n for n in spine], None, ["Hips", "Chest", None, "Chest2", "Neck", "Head"])
    for side in _SIDES:
        s = p + side
        arm = [s + "Shoulder", s + "Arm", s + "ForeArm", s + "Hand"]
        rows += _chain(arm, p + "Spine2", _limb_defaults(side, "arm"))
        for f, word in enumerate(_FINGER_WORDS):
            names = [f"{s}Hand{word}{k}" for k in (1, 2, 3)]
            rows += _chain(names, s + "Hand", _finger_defaults(side, f))
    for side in _SIDES:
        s = p + side
        leg = [s + "UpLeg", s + "Leg", s + "Foot", s + "ToeBase"]
        rows += _chain(leg, p + "Hips", _limb_defaults(side, "leg"))
    return rows


def _ue5_table() -> RigTable:
    spine = ["pelvis", "spine_01", "spine_02", "spine_03", "spine_04", "spine_05"]
    spine += ["neck_01", "neck_02", "head"]
    defaults = ["Hips", "Chest", None, None, None, "Chest2", "Neck", None, "Head"]
    rows = _chain(spine, None, defaults)
    for side in _SIDES:
        s = "_" + side[0].lower()
        arm = [f"clavicle{s}", f"upperarm{s}", f"lowerarm{s}", f"hand{s}"]
        rows += _chain(arm, "spine_05", _limb_defaults(side, "arm"))
        for f, word in enumerate(_FINGER_WORDS):
            w = word.lower()
            names, defaults = [f"{w}_0{k}{s}" for k in (1, 2, 3)], _finger_defaults(side, f)
            if w != "thumb":  # the UE5 Mannequin's metacarpals: every finger but the thumb
                names, defaults = [f"{w}_metacarpal{s}", *names], [None, *defaults]
            rows += _chain(names, f"hand{s}", defaults)
    for side in _SIDES:
        s = "_" + side[0].lower()
        leg = [f"thigh{s}", f"calf{s}", f"foot{s}", f"ball{s}"]
        rows += _chain(leg, "pelvis", _limb_defaults(side, "leg"))
    return rows


_UNITY_FINGER_WORDS = ("Thumb", "Index", "Middle", "Ring", "Little")
_UNITY_SEGMENTS = ("Proximal", "Intermediate", "Distal")


def _unity_humanoid_table() -> RigTable:
    spine = ["Hips", "Spine", "Chest", "UpperChest", "Neck", "Head"]
    rows = _chain(spine, None, ["Hips", "Chest", None, "Chest2", "Neck", "Head"])
    for side in _SIDES:
        arm = [f"{side}Shoulder", f"{side}UpperArm", f"{side}LowerArm", f"{side}Hand"]
        rows += _chain(arm, "UpperChest", _limb_defaults(side, "arm"))
        for f, word in enumerate(_UNITY_FINGER_WORDS):
            names = [f"{side}{word}{seg}" for seg in _UNITY_SEGMENTS]
            rows += _chain(names, f"{side}Hand", _finger_defaults(side, f))
    for side in _SIDES:
        leg = [f"{side}UpperLeg", f"{side}LowerLeg", f"{side}Foot", f"{side}Toes"]
        rows += _chain(leg, "Hips", _limb_defaults(side, "leg"))
    return rows


RIG_TABLES: dict[str, RigTable] = {
    "mixamo": _mixamo_table(),
    "ue5": _ue5_table(),
    "unity-humanoid": _unity_humanoid_table(),
}


def _rig_map(table: RigTable) -> dict[str, str]:
    return {default: joint for joint, _, default in table if default is not None}


SEG_MAP = _identity_map()
BEAT_MAP = _mixamo_like_map()
ZEGGS_MAP = _mixamo_like_map()  # same names as BEAT, without BEAT's metacarpal joints
BANDAI_MAP = _bandai_map()
SMPLX_MAP = _smplx_map()
MIXAMO_MAP = _rig_map(RIG_TABLES["mixamo"])
UE5_MAP = _rig_map(RIG_TABLES["ue5"])
UNITY_HUMANOID_MAP = _rig_map(RIG_TABLES["unity-humanoid"])

JOINT_MAPS: dict[str, dict[str, str]] = {
    "seg": SEG_MAP,
    "beat": BEAT_MAP,
    "zeggs": ZEGGS_MAP,
    "bandai": BANDAI_MAP,
    "smplx": SMPLX_MAP,
    "mixamo": MIXAMO_MAP,
    "ue5": UE5_MAP,
    "unity-humanoid": UNITY_HUMANOID_MAP,
}
# Joints that tell apart skeletons whose maps coincide (BEAT and ZEGGS, and both with a
# Mixamo skeleton once namespaces are set aside).
_SIGNATURES: dict[str, tuple[str, ...]] = {
    "beat": ("RightForeFoot", "LeftForeFoot", "RightHandRing"),
    "zeggs": ("RightForeArmEnd", "RightUpLegEnd"),
}


def _plain(name: str) -> str:
    """A joint name without its namespace (``mixamorig:Hips`` -> ``Hips``).

    Mixamo files name joints ``mixamorig:``, ``mixamorig1:`` ... or, once converted by
    some tools, with no prefix at all; matching names without namespaces finds them all.
    """
    return name.rsplit(":", 1)[-1]


def _plain_sources(joint_map: dict[str, str]) -> set[str]:
    return {_plain(s) for s in joint_map.values()}


def detect_skeleton(skeleton: Skeleton) -> str:
    """The name of the known skeleton (a key of :data:`JOINT_MAPS`) that fits by joint names.

    A map fits when the skeleton has every source joint it names (namespaces such as
    ``mixamorig:`` set aside); among fitting maps the one naming the most joints wins, then
    the one whose signature joints are present.
    """
    names = {_plain(n) for n in skeleton.names}
    fits = [k for k, m in JOINT_MAPS.items() if _plain_sources(m) <= names]
    if not fits:
        best = max(JOINT_MAPS, key=lambda k: len(_plain_sources(JOINT_MAPS[k]) & names))
        missing = sorted(_plain_sources(JOINT_MAPS[best]) - names)
        raise SemgestError(
            f"unknown skeleton ({len(names)} joints, root {skeleton.names[0]!r}); closest is "
            f"{best!r} but it lacks {', '.join(missing[:5])}"
            + (" ..." if len(missing) > 5 else "")
            + "; pass a joint_map"
        )

    def score(k: str) -> tuple[int, int]:
        signature = sum(n in names for n in _SIGNATURES.get(k, ()))
        return len(JOINT_MAPS[k]), signature

    return max(fits, key=score)


def joint_map_for(skeleton: Skeleton) -> dict[str, str]:
    """The joint map (default name -> source name) of a known skeleton, in its own names."""
    own = {_plain(n): n for n in skeleton.names}
    return {t: own[_plain(s)] for t, s in JOINT_MAPS[detect_skeleton(skeleton)].items()}
