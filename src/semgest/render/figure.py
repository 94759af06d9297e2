"""What to draw for a skeleton: bones as capsules, torso and palms as rounded plates, a head.

Everything is derived from the kinematic tree (``parents``, ``finger_mask``) and the clip's
average pose, so any rig renders; joint names only help to tell left from right.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from semgest.motion.motion import Motion
from semgest.render.style import DEFAULT_STYLE, Style

LEFT, CENTRE, RIGHT = 1, 0, -1

# "LeftHand", "left_wrist", "Hand_L", "L_Hip", "Spine.L"; and camel case "LHand" (case-sensitive).
_LEFT_NAME = re.compile(r"(?i:left|(^|[_.:\s-])l($|[_.:\s-]))|^[lL](?=[A-Z])")
_RIGHT_NAME = re.compile(r"(?i:right|(^|[_.:\s-])r($|[_.:\s-]))|^[rR](?=[A-Z])")

_THUMB_NAME = re.compile(r"thumb", re.IGNORECASE)
_TOP_NAME = re.compile(r"end|top|tip|nub", re.IGNORECASE)


@dataclass(frozen=True)
class Plate:
    """A filled, rounded 2D hull of some points (torso, palm), drawn at their mean depth."""

    points: np.ndarray  # point indices
    color: tuple[int, int, int]
    margin: float  # cm added around the hull: the plate's thickness
    detail: bool  # thin rim (palms)
    sort_bias: float  # cm added to the depth when sorting (see Figure.sort_bias)


@dataclass(frozen=True)
class Figure:
    """Drawable parts over "points": the joints, then the End Sites, then virtual points
    (the head's axis, chest corners, palm heels) that give the body its shape."""

    points: np.ndarray  # [T, P, 3] global positions in cm
    segments: np.ndarray  # [S, 2] point indices (from, to)
    radii: np.ndarray  # [S, 2] capsule radius in cm at each end
    colors: np.ndarray  # [S, 3] base colour, 0..255
    detail: np.ndarray  # [S] True for finger bones: thin rim, no highlight
    # cm added to a part's depth for the painter's sort: the body's core (spine, plates,
    # palms) sorts behind limbs level with it, so arms and fingers stay in front.
    sort_bias: np.ndarray  # [S]
    plates: list[Plate]
    height: float  # cm, the character's standing height over the clip
    pelvis: int  # point index of the pelvis
    body: np.ndarray  # [P] False for a root that only carries the body (not drawn or framed)
    legs: np.ndarray  # [P] True for points in the legs (left out of the upper-body view)


@dataclass(frozen=True)
class _Tree:
    """Per-point facts about the skeleton that the looks are derived from."""

    parents: np.ndarray
    side: np.ndarray  # LEFT / CENTRE / RIGHT
    finger: np.ndarray
    thumb: np.ndarray
    depth: np.ndarray  # bones from where the point's limb or finger leaves its parent part
    legs: np.ndarray
    chest: np.ndarray  # points whose hull is the chest plate
    hips: np.ndarray  # points whose hull is the pelvis plate
    neck_chain: np.ndarray  # spine points above the arms' attachment
    carrier: int | None  # a root that is not part of the body
    pelvis: int
    head: tuple[int, int | None] | None  # (joint the head sits on, its top End Site)


def build_figure(motion: Motion, style: Style = DEFAULT_STYLE) -> Figure:
    points, parents = _points_and_parents(motion)
    height = _height(points)
    tree = _tree(motion, points, parents, height)
    extra = _ExtraPoints(points)
    bones = _drawn_bones(tree)
    segments = [(int(parents[c]), c) for c in bones]
    radii = [tuple(r * height for r in _bone_radii(c, tree, style)) for c in bones]
    colors = [_bone_color(c, tree, style) for c in bones]
    detail = [bool(tree.finger[c]) for c in bones]
    bias = [_bone_sort_bias(c, tree, style) * height for c in bones]
    if tree.head is not None:
        ends, radius = _head_axis(points, tree, height, style)
        segments.append(tuple(extra.add(ends)))
        radii.append((radius, radius))
        colors.append(style.head)
        detail.append(False)
        bias.append(0.0)
    plates = _torso_plates(tree, extra.add(_chest_outline(points, tree, style)), height,
                           style)
    plates += _palm_plates(tree, extra, height, style)
    all_points = extra.all()
    legs = np.zeros(all_points.shape[1], dtype=bool)
    legs[: len(parents)] = tree.legs
    body = np.ones(all_points.shape[1], dtype=bool)
    if tree.carrier is not None:
        body[tree.carrier] = False
    return Figure(
        points=all_points,
        segments=np.array(segments, dtype=np.int64).reshape(-1, 2),
        radii=np.array(radii, dtype=np.float64).reshape(-1, 2),
        colors=np.array(colors, dtype=np.float64).reshape(-1, 3),
        detail=np.array(detail, dtype=bool),
        sort_bias=np.array(bias, dtype=np.float64),
        plates=plates,
        height=height,
        pelvis=tree.pelvis,
        body=body,
        legs=legs,
    )


class _ExtraPoints:
    """Virtual points appended after the skeleton's: head axis, chest corners, palm heels."""

    def __init__(self, points: np.ndarray) -> None:
        self._arrays = [points]
        self._count = points.shape[1]

    def add(self, points: np.ndarray) -> list[int]:
        """Append ``[T, k, 3]``; returns the k new point indices."""
        ids = list(range(self._count, self._count + points.shape[1]))
        self._arrays.append(points)
        self._count += points.shape[1]
        return ids

    def all(self) -> np.ndarray:
        return np.concatenate(self._arrays, axis=1)


# -- points -------------------------------------------------------------------------------
def _points_and_parents(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions followed by End Site positions (finger tips, head top, toes)."""
    ends, owners = motion.end_site_positions()
    points = np.concatenate([motion.positions(), ends], axis=1)
    parents = np.concatenate([motion.skeleton.parents, np.asarray(owners, dtype=np.int64)])
    return points, parents.astype(np.int64)


def _height(points: np.ndarray) -> float:
    """Median per-frame vertical extent: robust to a few frames with raised arms."""
    extent = points[..., 1].max(axis=1) - points[..., 1].min(axis=1)
    return max(float(np.median(extent)), 1e-3)


def _subtree(parents: np.ndarray, top: int) -> np.ndarray:
    inside = np.zeros(len(parents), dtype=bool)
    inside[top] = True
    for c in range(top + 1, len(parents)):
        if parents[c] >= 0 and inside[parents[c]]:
            inside[c] = True
    return inside


def _ancestors(parents: np.ndarray, point: int) -> list[int]:
    chain = []
    while parents[point] >= 0:
        point = int(parents[point])
        chain.append(point)
    return chain


# -- roles --------------------------------------------------------------------------------
def _tree(motion: Motion, points: np.ndarray, parents: np.ndarray, height: float) -> _Tree:
    mean = points.mean(axis=0)
    n_joints = len(motion.skeleton)
    finger = np.zeros(len(parents), dtype=bool)
    finger[:n_joints] = motion.skeleton.finger_mask
    finger[n_joints:] = finger[parents[n_joints:]]
    names = list(motion.skeleton.names) + [""] * (len(parents) - n_joints)
    side = _sides(names, parents, mean, height)
    depth = _chain_depth(parents, side, finger)
    carrier = _carrier_root(parents, points, height)
    pelvis = int(np.flatnonzero(parents == carrier)[0]) if carrier is not None else 0
    legs = _leg_points(parents, side, pelvis)
    head = _head(parents, side, finger, mean, names, n_joints)
    chest, hips, neck_chain = _torso_points(parents, side, finger, depth, legs, head, pelvis)
    thumb = _thumb_points(parents, finger, points, names)
    return _Tree(parents, side, finger, thumb, depth, legs, chest, hips, neck_chain, carrier,
                 pelvis, head)


def _sides(names: list[str], parents: np.ndarray, mean: np.ndarray, height: float) -> np.ndarray:
    """LEFT/RIGHT/CENTRE per point: by joint names when the rig names sides, else by x.

    The character faces +Z, so its left is at +X. Without names, a branch leaving the
    centre line at a fork takes the side its whole subtree lies on (an arm from its collar).
    """
    by_name = np.array([_name_side(n) for n in names])
    side = np.zeros(len(parents), dtype=np.int64)
    if np.any(by_name != CENTRE):
        for c in range(1, len(parents)):
            side[c] = side[parents[c]] if side[parents[c]] != CENTRE else by_name[c]
        return side
    n_kids = np.bincount(parents[parents >= 0], minlength=len(parents))
    for c in range(1, len(parents)):
        p = parents[c]
        if side[c] != CENTRE or side[p] != CENTRE:
            side[c] = side[c] or side[p]
            continue
        if n_kids[p] < 2:  # a chain that does not branch stays on the centre line
            continue
        branch = _subtree(parents, c)
        offset = float(mean[branch, 0].mean() - mean[p, 0])
        if abs(offset) > 0.03 * height:
            side[branch] = LEFT if offset > 0 else RIGHT
    return side


def _name_side(name: str) -> int:
    if _LEFT_NAME.search(name):
        return LEFT
    if _RIGHT_NAME.search(name):
        return RIGHT
    return CENTRE


def _chain_depth(parents, side, finger) -> np.ndarray:
    depth = np.zeros(len(parents), dtype=np.int64)
    for c in range(1, len(parents)):
        p = parents[c]
        same_part = side[p] == side[c] and finger[p] == finger[c]
        depth[c] = depth[p] + 1 if same_part else 0
    return depth


def _carrier_root(parents: np.ndarray, points: np.ndarray, height: float) -> int | None:
    """A root that only carries the hips from the floor (e.g. Bandai's joint_Root): not a bone."""
    kids = np.flatnonzero(parents == 0)
    root_above_floor = float(np.median(points[:, 0, 1] - points[..., 1].min(axis=1)))
    return 0 if len(kids) == 1 and root_above_floor < 0.15 * height else None


def _leg_points(parents, side, pelvis: int) -> np.ndarray:
    legs = np.zeros(len(parents), dtype=bool)
    for c in np.flatnonzero(parents == pelvis):
        if side[c] != CENTRE:
            legs |= _subtree(parents, int(c))
    return legs


def _head(parents, side, finger, mean, names, n_joints) -> tuple[int, int | None] | None:
    """(joint the head sits on, head top or None) from the highest leaf on the centre line.

    The leaf is the head's top when it is an End Site or a joint named like one (BEAT's
    "HeadEnd"); otherwise it is the head joint itself, with nothing above it.
    """
    has_child = np.zeros(len(parents), dtype=bool)
    has_child[parents[parents >= 0]] = True
    leaves = np.flatnonzero(~has_child & (side == CENTRE) & ~finger)
    leaves = leaves[leaves > 0]
    if len(leaves) == 0:
        return None
    top = int(leaves[np.argmax(mean[leaves, 1])])
    if top >= n_joints or _TOP_NAME.search(names[top]):
        return int(parents[top]), top
    return top, None


def _torso_points(parents, side, finger, depth, legs, head, pelvis):
    """Chest plate: the arm girdles and where they join the spine; pelvis plate: the hips.

    Also the neck chain: the spine above the arms' attachment, drawn as a thin bone that
    the chest plate hides up to the shoulders. The spine between the plates stays a thick
    bone, so the waist bends visibly.
    """
    body = _subtree(parents, pelvis)
    if head is not None:
        spine = np.zeros(len(parents), dtype=bool)
        spine[_ancestors(parents, head[0])] = True
        spine &= body
    else:
        spine = (side == CENTRE) & ~finger & body
    girdle = np.zeros(len(parents), dtype=bool)
    for c in range(1, len(parents)):
        p = parents[c]
        if side[c] != CENTRE and not finger[c]:
            joins_spine = depth[c] == 0 and spine[p]
            shoulder = depth[c] == 1 and girdle[p] and not legs[c]
            girdle[c] = joins_spine or shoulder
    hips = girdle & legs
    hips[pelvis] = True
    chest = girdle & ~legs
    attach = [int(parents[c]) for c in np.flatnonzero(chest & (depth == 0))]
    chest[attach] = True
    neck_chain = np.zeros(len(parents), dtype=bool)
    if attach:
        neck_chain = spine & (np.arange(len(parents)) > min(attach))
    return chest, hips, neck_chain


def _thumb_points(parents, finger, points, names) -> np.ndarray:
    """Each hand's thumb: named so, or else the finger chain rooted closest to the wrist."""
    thumb = np.zeros(len(parents), dtype=bool)
    named = np.flatnonzero(np.array([bool(_THUMB_NAME.search(n)) for n in names]) & finger)
    if len(named):
        for point in named:  # with its End Site, which has no name
            thumb |= _subtree(parents, int(point))
        return thumb
    for wrist, bases in _finger_bases(parents, finger).items():
        if len(bases) >= 4:
            offsets = points[:, bases] - points[:, wrist, None]
            dist = np.linalg.norm(offsets, axis=-1).mean(axis=0)
            thumb |= _subtree(parents, int(bases[np.argmin(dist)]))
    return thumb


def _finger_bases(parents, finger) -> dict[int, list[int]]:
    """Wrist point -> the first point of each finger hanging from it."""
    bases: dict[int, list[int]] = {}
    for c, p in enumerate(parents):
        if p >= 0 and finger[c] and not finger[p]:
            bases.setdefault(int(p), []).append(c)
    return bases


# -- looks --------------------------------------------------------------------------------
def _has_plate(members: np.ndarray) -> bool:
    return int(members.sum()) >= 2


def _drawn_bones(tree: _Tree) -> list[int]:
    """Child points of the bones drawn as capsules (plates replace the bones inside them)."""
    bones = []
    palms = _palms(tree)
    in_head = np.zeros(len(tree.parents), dtype=bool)  # head top, jaw, eyes: the head covers them
    if tree.head is not None:
        in_head = _subtree(tree.parents, tree.head[0])
    for c in range(1, len(tree.parents)):
        p = tree.parents[c]
        in_plate = any(_has_plate(m) and m[p] and m[c] for m in (tree.chest, tree.hips))
        metacarpal = p in palms and not tree.thumb[c]  # inside the palm plate
        if p != tree.carrier and not in_head[p] and not in_plate and not metacarpal:
            bones.append(c)
    return bones


def _bone_radii(c: int, tree: _Tree, style: Style) -> tuple[float, float]:
    """Radii (fractions of the height) at the parent and child end, tapering down each chain."""
    p = tree.parents[c]
    if tree.finger[c]:
        base = style.finger_radius * (style.thumb_scale if tree.thumb[c] else 1.0)
        ra = base * style.finger_taper ** tree.depth[p] if tree.finger[p] else base * 1.1
        return ra, base * style.finger_taper ** tree.depth[c]
    if tree.side[c] != CENTRE:
        def limb(q):
            return style.limb_radius * style.limb_taper ** max(tree.depth[q] - 1, 0)
        ra = style.trunk_radius if tree.side[p] == CENTRE else limb(p)
        return ra, limb(c)
    if tree.neck_chain[c] or (tree.head is not None and c == tree.head[0]):
        return style.neck_radius * 1.15, style.neck_radius
    return style.trunk_radius, style.trunk_radius


def _bone_sort_bias(c: int, tree: _Tree, style: Style) -> float:
    spine = tree.side[c] == CENTRE and not tree.finger[c]
    return 2.0 * style.trunk_radius if spine else 0.0


def _bone_color(c: int, tree: _Tree, style: Style) -> tuple[int, int, int]:
    p = tree.parents[c]
    if tree.finger[c]:
        if tree.thumb[c]:
            return style.thumb
        return style.left_fingers if tree.side[c] == LEFT else style.right_fingers
    if tree.side[c] == CENTRE or tree.side[p] == CENTRE:  # spine and the girdles
        return style.trunk
    return style.left if tree.side[c] == LEFT else style.right


def _torso_plates(tree: _Tree, outline_ids: list[int], height: float, style: Style) -> list[Plate]:
    plates = []
    if _has_plate(tree.chest):
        chest = np.concatenate([np.flatnonzero(tree.chest), outline_ids]).astype(np.int64)
        margin = style.torso_margin * height
        plates.append(Plate(chest, style.trunk, margin, False, margin))
    if _has_plate(tree.hips):
        margin = style.pelvis_margin * height
        plates.append(Plate(np.flatnonzero(tree.hips), style.trunk, margin, False, margin))
    return plates


def _palm_plates(tree: _Tree, extra: _ExtraPoints, height: float, style: Style) -> list[Plate]:
    """A palm per hand: the knuckles, the thumb's root, and a heel as wide as the wrist."""
    plates = []
    points = extra.all()
    for wrist, bases in _palms(tree).items():
        fingers = [b for b in bases if not tree.thumb[b]]
        spread = _widest_pair(points, fingers)
        half = style.palm_heel * spread
        heel = np.stack([points[:, wrist] + half, points[:, wrist] - half], axis=1)
        color = style.left_fingers if tree.side[wrist] == LEFT else style.right_fingers
        shade = tuple(int(v * style.palm_darkening) for v in color)
        margin = style.finger_radius * height
        ids = np.array([wrist, *bases, *extra.add(heel)], dtype=np.int64)
        plates.append(Plate(ids, shade, margin, True, 2 * margin))
    return plates


def _palms(tree: _Tree) -> dict[int, list[int]]:
    """Wrists with at least three fingers, which get a palm plate."""
    return {w: b for w, b in _finger_bases(tree.parents, tree.finger).items() if len(b) >= 3}


def _widest_pair(points: np.ndarray, ids: list[int]) -> np.ndarray:
    """``[T, 3]`` vector between the two of ``ids`` farthest apart on average (index, pinky)."""
    pts = points[:, ids]
    dist = np.linalg.norm(pts[:, :, None] - pts[:, None], axis=-1).mean(axis=0)
    i, j = np.unravel_index(np.argmax(dist), dist.shape)
    return points[:, ids[i]] - points[:, ids[j]]


def _chest_outline(points: np.ndarray, tree: _Tree, style: Style) -> np.ndarray:
    """Extra chest outline points ``[T, k, 3]``: a rib corner under each shoulder, and the
    spine at shoulder height (the top edge; the neck rises out of it).

    The joints alone would make the chest a triangle pointing down to where the collars
    attach; each corner is the shoulder brought down the spine to that attachment (and a
    little below), and in towards the spine, which gives a tapering rib cage.
    """
    spine = np.flatnonzero(tree.neck_chain)
    roots = np.flatnonzero(tree.chest & (tree.depth == 0) & (tree.side != CENTRE))
    if len(spine) == 0 or len(roots) == 0:
        return np.zeros((points.shape[0], 0, 3))
    corners, heights = [], []
    for root in roots:
        kids = [c for c in np.flatnonzero(tree.parents == root) if tree.chest[c]]
        shoulder = points[:, kids[0] if kids else root]
        attach = points[:, tree.parents[root]]
        up = points[:, spine.max()] - attach
        length = np.maximum(np.linalg.norm(up, axis=-1, keepdims=True), 1e-9)
        up = up / length
        along = np.sum((shoulder - attach) * up, axis=-1, keepdims=True)
        lateral = shoulder - attach - along * up
        corners.append(attach + (1 - style.rib_inset) * lateral - style.rib_drop * length * up)
        heights.append(attach + along * up)
    return np.stack([*corners, np.mean(heights, axis=0)], axis=1)


def _head_axis(points, tree: _Tree, height: float, style: Style) -> tuple[np.ndarray, float]:
    """Both ends ``[T, 2, 3]`` of the head capsule and its radius in cm.

    The head runs from the joint it sits on to its top End Site when that points along
    the neck; otherwise (no End Site, or one pointing elsewhere, e.g. at the face) it
    continues the neck's direction with a standard head length.
    """
    base, top = tree.head
    below = tree.parents[base]
    neck = points[:, base] - points[:, below] if below >= 0 else np.array([[0.0, 1.0, 0.0]])
    neck_dir = neck / np.maximum(np.linalg.norm(neck, axis=-1, keepdims=True), 1e-9)
    axis = neck_dir * style.head_length * height
    if top is not None:
        to_top = points[:, top] - points[:, base]
        cosine = np.sum(to_top * neck_dir, -1) / np.maximum(np.linalg.norm(to_top, axis=-1), 1e-9)
        if np.median(cosine) > 0.5:
            axis = to_top
    length = float(np.median(np.linalg.norm(axis, axis=-1)))
    lo, hi = style.head_radius_range
    radius = float(np.clip(style.head_width * length, lo * height, hi * height))
    ends = points[:, base, None] + axis[:, None] * np.array(style.head_span)[None, :, None]
    return ends, radius
