"""A neutral humanoid mesh of our own, built procedurally from any skeleton's rest pose.

Limbs, neck and fingers are tubes swept along their joint chains (rings at and between
the joints, rounded caps), skinned by arc length so that a joint blends smoothly from its
parent's bone to its own; the torso, head, palms and feet are rounded convex volumes
skinned by distance to their bones. Works for any rig: body parts are found from the
hierarchy and the rest pose (finger joints by name), not from joint-name tables.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import trimesh

from semgest.errors import SemgestError
from semgest.motion.skeleton import Skeleton

MAX_INFLUENCES = 4
# Radii as fractions of the body height (a 175 cm adult: upper arm 4.6 cm, thigh 7.9 cm).
_LIMB_RADII = {
    "arm": (0.026, 0.022, 0.017),  # shoulder, elbow, wrist
    "leg": (0.045, 0.030, 0.021),  # hip, knee, ankle
}
_NECK_RADIUS = 0.030
_FINGER_RADIUS = 0.0050  # at the knuckle, relative to the body height
_THUMB_RADIUS = 0.0060
_FINGER_TAPER = 0.80  # radius at the tip relative to the knuckle
_HELPER_WORDS = ("twist", "roll", "helper", "ik_", "_ik", "ctrl", "corrective")


@dataclass
class CharacterMesh:
    """A skinned triangle mesh in the bind pose (the skeleton's rest pose), centimetres."""

    vertices: np.ndarray  # [V, 3] float
    normals: np.ndarray  # [V, 3] unit
    triangles: np.ndarray  # [F, 3] vertex indices, counter-clockwise seen from outside
    joints: np.ndarray  # [V, 4] joint indices
    weights: np.ndarray  # [V, 4] skin weights, each row sums to 1

    @property
    def num_triangles(self) -> int:
        return len(self.triangles)


class _Builder:
    """Collects closed parts, each with per-vertex weights over all joints."""

    def __init__(self, num_joints: int):
        self.num_joints = num_joints
        self.vertices: list[np.ndarray] = []
        self.triangles: list[np.ndarray] = []
        self.weights: list[np.ndarray] = []
        self.count = 0

    def add(self, vertices: np.ndarray, triangles: np.ndarray, weights: np.ndarray) -> None:
        triangles = _outward(vertices, triangles)
        self.vertices.append(vertices)
        self.triangles.append(triangles + self.count)
        self.weights.append(weights)
        self.count += len(vertices)

    def finish(self) -> CharacterMesh:
        if not self.vertices:
            raise SemgestError("the skeleton has no bones to build a character mesh on")
        vertices = np.concatenate(self.vertices)
        triangles = np.concatenate(self.triangles).astype(np.int64)
        joints, weights = _top_influences(np.concatenate(self.weights))
        return CharacterMesh(vertices, _vertex_normals(vertices, triangles), triangles,
                             joints, weights)


def build_character(skeleton: Skeleton) -> CharacterMesh:
    """A neutral humanoid mesh (geometry and skin weights) for ``skeleton``'s rest pose.

    A rig whose body plan is not recognised (no two hands with fingers, no two legs) gets
    a tube along every bone instead.
    """
    rest = skeleton.rest_positions()
    builder = _Builder(len(skeleton))
    height = _body_height(skeleton, rest)
    body = _find_body(skeleton, rest)
    covered: set[int] = set()
    if body is not None:
        covered = _add_body(builder, skeleton, rest, height, body)
    for chain in _chains(skeleton):
        if all(j in covered for j in chain[1:]) or _is_helper(skeleton.names[chain[-1]]):
            continue
        _add_bone_chain(builder, skeleton, rest, height, chain)
    return builder.finish()


def _add_bone_chain(builder: _Builder, skeleton: Skeleton, rest: np.ndarray, height: float,
                    chain: list[int]) -> None:
    points = _chain_points(skeleton, rest, chain)
    if len(points) < 2:
        return
    finger = bool(skeleton.finger_mask[chain[-1]])
    radii = np.full(len(points), (_FINGER_RADIUS if finger else 0.012) * height)
    pre = int(skeleton.parents[chain[0]])
    _add_tube(builder, np.array(points), radii, chain[:len(points) - 1],
              None if pre < 0 else pre, sections=6 if finger else 8)


# -- body parts ---------------------------------------------------------------------------
@dataclass
class _Body:
    """Joint chains of a humanoid, found from the hierarchy and the rest pose."""

    spine: list[int]  # hips .. the joint where the arms branch off
    neck: list[int]  # below the branch joint .. head
    arms: list[list[int]]  # below the branch joint .. wrist
    legs: list[list[int]]  # below the hips .. the lowest joint of the foot
    fingers: dict[int, list[list[int]]]  # wrist -> finger chains, thumb first


def _find_body(skeleton: Skeleton, rest: np.ndarray) -> _Body | None:
    fingers = skeleton.finger_mask
    wrists = sorted({int(skeleton.parents[j]) for j in range(len(skeleton))
                     if fingers[j] and skeleton.parents[j] >= 0
                     and not fingers[skeleton.parents[j]]})
    if len(wrists) != 2:
        return None
    branch = _common_ancestor(skeleton, wrists)
    arm_side = set(skeleton.descendants(branch))
    feet = []
    for side in (1.0, -1.0):
        leaves = [j for j in range(len(skeleton)) if not skeleton.children(j)
                  and j not in arm_side and side * rest[j, 0] > 0
                  and not _is_helper(skeleton.names[j])]
        if not leaves:
            return None
        feet.append(min(leaves, key=lambda j: rest[j, 1]))
    hips = _common_ancestor(skeleton, feet)
    spine = _path(skeleton, hips, branch)
    arms = [_path(skeleton, branch, w)[1:] for w in wrists]
    legs = [_path(skeleton, hips, f)[1:] for f in feet]
    in_arms = {j for arm in arms for j in arm}
    others = [j for j in skeleton.descendants(branch) if j not in in_arms
              and not any(j in skeleton.descendants(w) for w in wrists)]
    if not spine or any(len(a) < 3 for a in arms) or any(len(g) < 3 for g in legs) \
            or not others:
        return None
    top = max(others, key=lambda j: rest[j, 1])
    neck = _path(skeleton, branch, top)[1:]
    hands = {}
    for w in wrists:
        chains = [_single_chain(skeleton, c) for c in skeleton.children(w)]
        chains.sort(key=lambda c: np.linalg.norm(rest[c[0]] - rest[w]))  # the thumb sits nearest
        hands[w] = chains
    return _Body(spine, neck, arms, legs, hands)


def _add_body(builder: _Builder, skeleton: Skeleton, rest: np.ndarray, height: float,
              body: _Body) -> set[int]:
    """Torso, neck and head, limbs, hands and feet; returns the joints they cover."""
    sole = _sole_height(skeleton, rest, height)
    _add_torso(builder, rest, height, body)
    head = _add_neck_and_head(builder, skeleton, rest, height, body.neck)
    for arm in body.arms:
        limb = arm[-3:]
        radii = np.array(_LIMB_RADII["arm"]) * height
        _add_tube(builder, rest[limb], radii, limb[:2], int(skeleton.parents[limb[0]]),
                  sections=10, rings_per_segment=4)
    for leg in body.legs:
        limb = leg[:3]
        radii = np.array(_LIMB_RADII["leg"]) * height
        _add_tube(builder, rest[limb], radii, limb[:2], int(skeleton.parents[limb[0]]),
                  sections=10, rings_per_segment=4)
        _add_foot(builder, skeleton, rest, height, leg, sole)
    for wrist, chains in body.fingers.items():
        _add_hand(builder, skeleton, rest, height, wrist, chains)
    covered = set(body.spine) | set(body.neck) | set(skeleton.descendants(head))
    for limb in body.arms + body.legs:
        covered |= set(limb) | set(skeleton.descendants(limb[-1]))
    return covered


def _add_torso(builder: _Builder, rest: np.ndarray, height: float, body: _Body) -> None:
    """A rounded hull over the pelvis, the spine, the collars and the shoulders."""
    spine = body.spine
    centers, radii = [], []
    for k, j in enumerate(spine):
        t = k / max(len(spine) - 1, 1)  # waist narrower than pelvis and chest
        width = 0.075 - 0.02 * np.sin(np.pi * min(t * 1.6, 1.0)) + 0.012 * t
        depth = 0.058 - 0.006 * np.sin(np.pi * min(t * 1.6, 1.0))
        centers.append(rest[j])
        radii.append(np.array([width, 0.035, depth]) * height)
    for leg in body.legs:
        centers.append(rest[leg[0]])
        radii.append(np.array([0.045, 0.045, 0.052]) * height)
    for arm in body.arms:
        for j, r in zip(arm[:-2], (0.038, 0.030), strict=False):
            centers.append(rest[j])
            radii.append(np.array([r, 0.03, 0.045]) * height)
    centers.append(rest[body.neck[0]])
    radii.append(np.array([0.045, 0.025, 0.04]) * height)
    vertices, triangles = _hull_of_ellipsoids(centers, radii)
    segments = _segments_of(rest, [spine] + [[spine[0], *g[:2]] for g in body.legs]
                            + [[spine[-1], *a[:-1]] for a in body.arms]
                            + [[spine[-1], *body.neck[:2]]])
    weights = _proximity_weights(vertices, segments, builder.num_joints, 0.015 * height)
    builder.add(vertices, triangles, weights)


def _add_neck_and_head(builder: _Builder, skeleton: Skeleton, rest: np.ndarray, height: float,
                       neck: list[int]) -> int:
    """A neck tube and an ellipsoid head; returns the head joint."""
    head = neck[-1]
    tip = _tip(skeleton, rest, head)
    if tip is None and len(neck) >= 2 and not skeleton.children(head):
        head, tip = neck[-2], rest[head]  # a "head top" leaf joint marks the crown
        neck = neck[:-1]
    if tip is None:
        tip = rest[head] + np.array([0.0, 0.09 * height, 0.0])
    if len(neck) >= 2:
        radii = np.full(len(neck), _NECK_RADIUS * height)
        _add_tube(builder, rest[neck], radii, neck[:-1], int(skeleton.parents[neck[0]]),
                  sections=10, rings_per_segment=2)
    up = tip - rest[head]
    length = float(np.linalg.norm(up))
    up = up / length
    center = rest[head] + 0.45 * length * up + np.array([0.0, 0.0, 0.06 * length])
    vertices, triangles = _ellipsoid(center, np.array([0.5, 0.62, 0.6]) * length)
    along = (vertices - rest[head]) @ up
    weights = np.zeros((len(vertices), builder.num_joints))
    on_head = _smoothstep((along + 0.2 * length) / (0.4 * length))
    weights[:, head] = on_head
    weights[:, int(skeleton.parents[head])] += 1 - on_head
    builder.add(vertices, triangles, weights)
    return head


def _add_hand(builder: _Builder, skeleton: Skeleton, rest: np.ndarray, height: float,
              wrist: int, chains: list[list[int]]) -> None:
    """A flat rounded palm over the knuckles and a tapered tube along each finger."""
    forearm = int(skeleton.parents[wrist])
    thumb = chains[0] if len(chains) >= 5 else None
    bases = [c[0] for c in chains if c is not thumb]
    along = np.mean(rest[bases], axis=0) - rest[wrist]
    across = rest[bases[0]] - rest[bases[-1]] if len(bases) > 1 else _perpendicular(along)
    normal = _unit(np.cross(along, across))
    palm_r = 0.016 * height
    centers = [rest[wrist], rest[wrist] + 0.35 * along]
    radii = [palm_r * np.array([1.0, 0.55]), palm_r * np.array([1.05, 0.6])]
    for b in bases:
        centers.append(rest[b])
        radii.append(_FINGER_RADIUS * height * np.array([1.25, 1.0]))
    if thumb is not None:
        centers.append(rest[thumb[0]])
        radii.append(_THUMB_RADIUS * height * np.array([1.4, 1.2]))
    vertices, triangles = _hull_of_flat_spheres(centers, radii, normal)
    segments = [(rest[forearm], rest[wrist], forearm)]
    segments += [(rest[wrist], rest[c[0]], wrist) for c in chains]
    segments += [(rest[c[0]], rest[c[1]], c[0]) for c in chains if len(c) > 1]
    weights = _proximity_weights(vertices, segments, builder.num_joints,
                                 _FINGER_RADIUS * height)
    builder.add(vertices, triangles, weights)
    for chain in chains:
        points = _chain_points(skeleton, rest, chain)
        if len(points) < 2:
            continue
        base = (_THUMB_RADIUS if chain is thumb else _FINGER_RADIUS) * height
        radii = base * np.linspace(1.0, _FINGER_TAPER, len(points))
        _add_tube(builder, np.array(points), radii, chain[:len(points) - 1], wrist,
                  sections=6, rings_per_segment=2, cap_rings=1)


def _add_foot(builder: _Builder, skeleton: Skeleton, rest: np.ndarray, height: float,
              leg: list[int], sole: float) -> None:
    """A rounded hull from the heel over the ball to the toe tip, resting on the sole."""
    ankle, toes = leg[2], leg[3:]
    points = [rest[j] for j in toes]
    tip = _tip(skeleton, rest, leg[-1])
    if tip is not None:
        points.append(tip)
    if not points:
        points.append(rest[ankle] + np.array([0.0, sole - rest[ankle, 1], 0.08 * height]))
    forward = points[-1] - rest[ankle]
    forward[1] = 0.0
    forward = _unit(forward)
    heel_r = 0.018 * height
    heel = rest[ankle] - 0.02 * height * forward
    heel[1] = sole + heel_r
    centers = [rest[ankle], heel]
    radii = [np.full(3, _LIMB_RADII["leg"][2] * height), np.full(3, heel_r)]
    for p in points:
        thick = max(p[1] - sole, 0.005 * height)
        centers.append(p)
        radii.append(np.array([0.024 * height, thick, max(thick, 0.012 * height)]))
    vertices, triangles = _hull_of_ellipsoids(centers, radii)
    chain = [leg[1], ankle, *toes]
    segments = _segments_of(rest, [chain])
    if tip is not None:
        segments.append((rest[leg[-1]], tip, leg[-1]))
    weights = _proximity_weights(vertices, segments, builder.num_joints, 0.01 * height)
    builder.add(vertices, triangles, weights)


def _sole_height(skeleton: Skeleton, rest: np.ndarray, height: float) -> float:
    """Where the soles are: just under the lowest joint, on the floor if that is near y=0."""
    tips = [rest[j] + o for j, o in skeleton.end_sites.items()]
    lowest = float(np.concatenate([rest, np.reshape(tips, (-1, 3))])[:, 1].min())
    sole = lowest - 0.006 * height
    return max(sole, 0.0) if 0.0 <= lowest < 0.03 * height else sole


# -- volumes and weights by distance ----------------------------------------------------------
def _unit_sphere(subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(sphere.vertices), np.asarray(sphere.faces)


def _ellipsoid(center: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    vertices, faces = _unit_sphere(2)
    return center + vertices * radii, faces


def _hull(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    hull = trimesh.convex.convex_hull(points)
    return np.asarray(hull.vertices, dtype=np.float64), np.asarray(hull.faces, dtype=np.int64)


def _hull_of_ellipsoids(centers: list, radii: list) -> tuple[np.ndarray, np.ndarray]:
    unit, _ = _unit_sphere(1)
    return _hull(np.concatenate([c + unit * r for c, r in zip(centers, radii, strict=True)]))


def _hull_of_flat_spheres(centers: list, radii: list, normal: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Hull of spheres squashed along ``normal``; radii are (in plane, along normal)."""
    unit, _ = _unit_sphere(1)
    height = unit @ normal
    parts = [c + r[0] * (unit - np.outer(height, normal)) + r[1] * np.outer(height, normal)
             for c, r in zip(centers, radii, strict=True)]
    return _hull(np.concatenate(parts))


def _segments_of(rest: np.ndarray, chains: list[list[int]]) -> list[tuple]:
    """(start, end, owner) for each bone of each chain; the owner is the start joint."""
    return [(rest[a], rest[b], a) for chain in chains for a, b in itertools.pairwise(chain)
            if np.linalg.norm(rest[b] - rest[a]) > 1e-6]


def _proximity_weights(vertices: np.ndarray, segments: list[tuple], num_joints: int,
                       falloff: float) -> np.ndarray:
    """Weights from each vertex's distance to the bones: the nearest bone dominates, others
    fade within ``falloff`` centimetres of it."""
    distances = np.stack([_segment_distance(vertices, a, b) for a, b, _ in segments], 1)
    closeness = np.exp(-(distances - distances.min(axis=1, keepdims=True)) / falloff)
    weights = np.zeros((len(vertices), num_joints))
    for k, (_, _, owner) in enumerate(segments):
        weights[:, owner] += closeness[:, k]
    return weights


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


# -- skeleton analysis ------------------------------------------------------------------------
def _body_height(skeleton: Skeleton, rest: np.ndarray) -> float:
    tips = [rest[j] + o for j, o in skeleton.end_sites.items()]
    ys = np.concatenate([rest, np.reshape(tips, (-1, 3))])[:, 1]
    height = float(ys.max() - ys.min())
    if not np.isfinite(height) or height <= 0:
        raise SemgestError("the skeleton's rest pose has no height to build a character on")
    return height


def _chains(skeleton: Skeleton) -> list[list[int]]:
    """Joint chains: each starts at a child of a branching joint and follows single children."""
    children = [skeleton.children(j) for j in range(len(skeleton))]
    chains = []
    for start in range(len(skeleton)):
        parent = skeleton.parents[start]
        if parent >= 0 and len(children[parent]) == 1:
            continue
        chain = [start] if parent < 0 else [int(parent), start]
        while len(children[chain[-1]]) == 1:
            chain.append(children[chain[-1]][0])
        chains.append(chain)
    return chains


def _is_helper(name: str) -> bool:
    return any(word in name.lower() for word in _HELPER_WORDS)


def _path(skeleton: Skeleton, ancestor: int, joint: int) -> list[int]:
    """Joints from ``ancestor`` down to ``joint`` (empty when it is not an ancestor)."""
    path = [joint]
    while path[-1] != ancestor:
        parent = int(skeleton.parents[path[-1]])
        if parent < 0:
            return []
        path.append(parent)
    return path[::-1]


def _common_ancestor(skeleton: Skeleton, joints: list[int]) -> int:
    first = _path(skeleton, 0, joints[0])
    for j in joints[1:]:
        other = set(_path(skeleton, 0, j))
        first = [a for a in first if a in other]
    return first[-1]


def _single_chain(skeleton: Skeleton, start: int) -> list[int]:
    """``start`` and its descendants while each has exactly one non-helper child."""
    chain = [start]
    while True:
        kids = [c for c in skeleton.children(chain[-1]) if not _is_helper(skeleton.names[c])]
        if len(kids) != 1:
            return chain
        chain.append(kids[0])


def _chain_points(skeleton: Skeleton, rest: np.ndarray, chain: list[int]) -> list[np.ndarray]:
    """The chain's joint positions, then its tip where it has one."""
    tip = _tip(skeleton, rest, chain[-1])
    return [rest[j] for j in chain] + ([] if tip is None else [tip])


def _tip(skeleton: Skeleton, rest: np.ndarray, joint: int) -> np.ndarray | None:
    if joint in skeleton.end_sites:
        return rest[joint] + skeleton.end_sites[joint]
    return None


# -- tubes ------------------------------------------------------------------------------------
def _add_tube(builder: _Builder, points: np.ndarray, radii: np.ndarray, owners: list[int],
              before: int | None, sections: int, rings_per_segment: int = 3,
              cap_rings: int = 2) -> None:
    """A tube along ``points``; segment k moves with joint ``owners[k]``; ``before`` owns the
    rounded start cap (the joint the chain hangs from)."""
    vertices, triangles, arc = _tube(points, radii, sections, rings_per_segment, cap_rings)
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    joints_at = np.concatenate([[0.0], np.cumsum(lengths)])
    sequence = ([before] if before is not None else []) + list(owners)
    boundaries, widths = [], []
    if before is not None:
        boundaries.append(0.0)
        widths.append(min(0.9 * radii[0], 0.4 * lengths[0]))
    for k in range(1, len(owners)):
        boundaries.append(joints_at[k])
        widths.append(min(1.2 * radii[k], 0.4 * lengths[k - 1], 0.4 * lengths[k]))
    passed = [np.ones_like(arc)]
    passed += [_smoothstep((arc - b) / (2 * max(w, 1e-6)) + 0.5)
               for b, w in zip(boundaries, widths, strict=True)]
    passed.append(np.zeros_like(arc))
    weights = np.zeros((len(vertices), builder.num_joints))
    for i, owner in enumerate(sequence):
        weights[:, owner] += np.clip(passed[i] - passed[i + 1], 0.0, None)
    builder.add(vertices, triangles, weights)


def _tube(points: np.ndarray, radii: np.ndarray, sections: int, rings_per_segment: int,
          cap_rings: int = 2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, triangles and the arc length of each vertex of a capped swept tube."""
    directions = _unit(np.diff(points, axis=0))
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    centers, ring_dirs, ring_radii, arcs = [], [], [], []
    start_arc = 0.0
    for k in range(len(directions)):
        for i in range(rings_per_segment):
            t = i / rings_per_segment
            centers.append(points[k] + t * (points[k + 1] - points[k]))
            ring_radii.append((1 - t) * radii[k] + t * radii[k + 1])
            turn = directions[k - 1] + directions[k] if (i == 0 and k > 0) else directions[k]
            ring_dirs.append(_unit(turn))
            arcs.append(start_arc + t * lengths[k])
        start_arc += lengths[k]
    centers.append(points[-1])
    ring_dirs.append(directions[-1])
    ring_radii.append(radii[-1])
    arcs.append(start_arc)
    angles = np.linspace(0, np.pi / 2, cap_rings + 2)[1:-1]
    head = [(points[0] - directions[0] * radii[0] * np.sin(a), radii[0] * np.cos(a),
             -radii[0] * np.sin(a)) for a in angles[::-1]]
    tail = [(points[-1] + directions[-1] * radii[-1] * np.sin(a), radii[-1] * np.cos(a),
             start_arc + radii[-1] * np.sin(a)) for a in angles]
    centers = [c for c, _, _ in head] + centers + [c for c, _, _ in tail]
    ring_radii = [r for _, r, _ in head] + ring_radii + [r for _, r, _ in tail]
    arcs = [s for _, _, s in head] + arcs + [s for _, _, s in tail]
    ring_dirs = [directions[0]] * len(head) + ring_dirs + [directions[-1]] * len(tail)

    theta = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    u = _perpendicular(ring_dirs[0])
    rings = []
    for center, d, r in zip(centers, ring_dirs, ring_radii, strict=True):
        u = _unit(u - np.dot(u, d) * d)  # parallel transport keeps the rings untwisted
        v = np.cross(d, u)
        rings.append(center + r * (np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * v))
    first_pole = points[0] - directions[0] * radii[0]
    last_pole = points[-1] + directions[-1] * radii[-1]
    vertices = np.concatenate([[first_pole], *rings, [last_pole]])
    arc = np.concatenate([[-radii[0]], np.repeat(arcs, sections), [start_arc + radii[-1]]])

    n_rings = len(rings)
    ring_start = 1 + sections * np.arange(n_rings)
    i = np.arange(sections)
    j = (i + 1) % sections
    faces = [np.stack([np.zeros(sections, int), ring_start[0] + j, ring_start[0] + i], 1)]
    for a, b in itertools.pairwise(ring_start):
        faces.append(np.stack([a + i, a + j, b + j], 1))
        faces.append(np.stack([a + i, b + j, b + i], 1))
    last = len(vertices) - 1
    faces.append(np.stack([np.full(sections, last), ring_start[-1] + i, ring_start[-1] + j], 1))
    return vertices, np.concatenate(faces), arc


# -- helpers ----------------------------------------------------------------------------------
def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(norm > 1e-12, norm, 1.0)


def _perpendicular(d: np.ndarray) -> np.ndarray:
    helper = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    return _unit(np.cross(d, helper))


def _outward(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Triangles wound counter-clockwise from outside (positive enclosed volume)."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    volume = np.einsum("ij,ij->", a, np.cross(b, c))
    return triangles if volume >= 0 else triangles[:, ::-1].copy()


def _vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)  # area-weighted
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, triangles[:, k], face_normals)
    return _unit(normals)


def _top_influences(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The four strongest joints of each vertex and their weights, renormalised to sum 1."""
    order = np.argsort(-weights, axis=1)[:, :MAX_INFLUENCES]
    top = np.take_along_axis(weights, order, axis=1)
    total = top.sum(axis=1, keepdims=True)
    if np.any(total <= 0):
        raise SemgestError("a character vertex has no skin weight")
    top = top / total
    order = np.where(top > 0, order, 0)
    return order.astype(np.int64), top


def skin_vertices(mesh: CharacterMesh, motion, frame: int) -> np.ndarray:
    """The mesh posed at ``frame`` of ``motion`` by linear blend skinning ``[V, 3]`` (cm)."""
    rotations, positions = motion.forward_kinematics()
    rest = motion.skeleton.rest_positions()
    local = mesh.vertices[:, None, :] - rest[mesh.joints]  # [V, 4, 3] relative to each bone
    moved = np.einsum("vkab,vkb->vka", rotations[frame][mesh.joints], local)
    moved += positions[frame][mesh.joints]
    return np.einsum("vk,vka->va", mesh.weights, moved)
