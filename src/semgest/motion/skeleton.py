"""The kinematic tree: joint names, parents, rest offsets, BVH channels, joint roles."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from semgest.errors import SemgestError

POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")

# Joint roles are read from names, so that any skeleton (SeG, BEAT, SMPL-X, ...) splits
# into body and hands without per-dataset index tables.
_FINGER_WORDS = re.compile(r"finger|thumb|index|middle|ring|pinky|little", re.IGNORECASE)
_WRIST_WORDS = re.compile(r"wrist|hand", re.IGNORECASE)
_END_WORDS = re.compile(r"end$", re.IGNORECASE)


@dataclass
class Skeleton:
    """A joint hierarchy in topological order (every parent comes before its children).

    ``offsets`` are rest-pose translations from the parent, in the file's units (cm for
    BVH). ``channels`` holds each joint's BVH channel names in file order; ``end_sites``
    maps a joint index to the offset of its End Site (kept for round trips and drawing
    finger tips).
    """

    names: list[str]
    parents: np.ndarray
    offsets: np.ndarray
    channels: list[tuple[str, ...]]
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.names = list(self.names)
        self.parents = np.asarray(self.parents, dtype=np.int64)
        self.offsets = np.asarray(self.offsets, dtype=np.float64).reshape(-1, 3)
        self.channels = [tuple(c) for c in self.channels]
        n = len(self.names)
        if not (len(self.parents) == len(self.offsets) == len(self.channels) == n):
            raise SemgestError("skeleton arrays disagree on the number of joints")
        if len(set(self.names)) != n:
            raise SemgestError("skeleton has duplicate joint names")
        if n == 0 or self.parents[0] != -1:
            raise SemgestError("skeleton must start with a root joint (parent -1)")
        bad = [j for j in range(1, n) if not 0 <= self.parents[j] < j]
        if bad:
            raise SemgestError(f"joint {self.names[bad[0]]!r} comes before its parent")
        self._index = {name: j for j, name in enumerate(self.names)}

    # -- lookup ---------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.names)

    @property
    def num_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise SemgestError(f"no joint named {name!r} in the skeleton") from None

    def get(self, name: str) -> int | None:
        return self._index.get(name)

    def children(self, joint: int) -> list[int]:
        return [j for j in range(len(self.names)) if self.parents[j] == joint]

    def descendants(self, joint: int) -> list[int]:
        inside = np.zeros(len(self.names), dtype=bool)
        inside[joint] = True
        for j in range(joint + 1, len(self.names)):
            inside[j] = inside[self.parents[j]]
        inside[joint] = False
        return [int(j) for j in np.flatnonzero(inside)]

    # -- roles ----------------------------------------------------------------------------
    @property
    def finger_mask(self) -> np.ndarray:
        """True for finger joints: named as fingers, or anywhere below a wrist/hand joint."""
        mask = np.array([bool(_FINGER_WORDS.search(n)) for n in self.names])
        for j, name in enumerate(self.names):
            if _WRIST_WORDS.search(name) and not mask[j] and not _END_WORDS.search(name):
                mask[self.descendants(j)] = True
        return mask

    @property
    def finger_joints(self) -> list[int]:
        return [int(j) for j in np.flatnonzero(self.finger_mask)]

    @property
    def body_joints(self) -> list[int]:
        return [int(j) for j in np.flatnonzero(~self.finger_mask)]

    # -- channels -------------------------------------------------------------------------
    @property
    def num_channels(self) -> int:
        return sum(len(c) for c in self.channels)

    def rotation_order(self, joint: int) -> str:
        """The BVH Euler order of a joint, e.g. ``"ZXY"`` ("" when it has no rotation)."""
        return "".join(c[0].upper() for c in self.channels[joint] if c in ROTATION_CHANNELS)

    def has_position(self, joint: int) -> bool:
        return any(c in POSITION_CHANNELS for c in self.channels[joint])

    # -- geometry -------------------------------------------------------------------------
    def rest_positions(self) -> np.ndarray:
        """Global joint positions ``[J, 3]`` with every local rotation at identity."""
        pos = np.zeros((len(self.names), 3))
        for j in range(len(self.names)):
            p = self.parents[j]
            pos[j] = self.offsets[j] if p < 0 else pos[p] + self.offsets[j]
        return pos

    def with_channels(self, channels: list[tuple[str, ...]]) -> Skeleton:
        return Skeleton(self.names, self.parents, self.offsets, channels, dict(self.end_sites))

    def copy(self) -> Skeleton:
        return Skeleton(
            list(self.names),
            self.parents.copy(),
            self.offsets.copy(),
            list(self.channels),
            {j: v.copy() for j, v in self.end_sites.items()},
        )
