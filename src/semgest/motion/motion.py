"""A motion clip: a skeleton, a frame rate, root translation and local joint rotations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from semgest.errors import SemgestError
from semgest.motion.rotations import quat_to_matrix
from semgest.motion.skeleton import Skeleton


@dataclass
class Motion:
    """``rotations`` are local joint rotations as quaternions ``[T, J, 4]`` (x, y, z, w).

    ``root_translation`` ``[T, 3]`` is the root joint's position. ``local_translations``
    ``[T, J, 3]`` is only set for files that animate translations of non-root joints (BVH
    with 6 channels everywhere); ``None`` means every joint sits at its rest offset.
    """

    skeleton: Skeleton
    fps: float
    root_translation: np.ndarray
    rotations: np.ndarray
    local_translations: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.root_translation = np.asarray(self.root_translation, dtype=np.float64)
        self.rotations = np.asarray(self.rotations, dtype=np.float64)
        t, j = self.rotations.shape[:2]
        if self.rotations.shape != (t, j, 4) or j != len(self.skeleton):
            raise SemgestError(
                f"rotations have shape {self.rotations.shape}, "
                f"expected [T, {len(self.skeleton)}, 4]"
            )
        if self.root_translation.shape != (t, 3):
            raise SemgestError(f"root translation has shape {self.root_translation.shape}")
        if self.local_translations is not None:
            self.local_translations = np.asarray(self.local_translations, dtype=np.float64)
            if self.local_translations.shape != (t, j, 3):
                raise SemgestError("local translations do not match the rotations' shape")
        if not (self.fps > 0 and np.isfinite(self.fps)):
            raise SemgestError(f"frame rate must be positive and finite, got {self.fps}")

    # -- basic properties -----------------------------------------------------------------
    @property
    def num_frames(self) -> int:
        return int(self.rotations.shape[0])

    def __len__(self) -> int:
        return self.num_frames

    @property
    def seconds(self) -> float:
        return self.num_frames / self.fps

    def slice(self, start: int, stop: int) -> Motion:
        lt = None if self.local_translations is None else self.local_translations[start:stop]
        return Motion(
            self.skeleton,
            self.fps,
            self.root_translation[start:stop],
            self.rotations[start:stop],
            lt,
        )

    def copy(self) -> Motion:
        lt = None if self.local_translations is None else self.local_translations.copy()
        return Motion(
            self.skeleton, self.fps, self.root_translation.copy(), self.rotations.copy(), lt
        )

    # -- kinematics -----------------------------------------------------------------------
    def joint_translations(self) -> np.ndarray:
        """Per-frame local translations ``[T, J, 3]``; rest offsets where not animated."""
        if self.local_translations is not None:
            out = self.local_translations.copy()
        else:
            out = np.broadcast_to(self.skeleton.offsets, (*self.rotations.shape[:2], 3)).copy()
        out[:, 0] = self.root_translation
        return out

    def forward_kinematics(self) -> tuple[np.ndarray, np.ndarray]:
        """Global rotation matrices ``[T, J, 3, 3]`` and positions ``[T, J, 3]``."""
        glob, pos = self._joint_major_fk(leaf_rotations=True)
        return np.ascontiguousarray(glob.swapaxes(0, 1)), np.ascontiguousarray(pos.swapaxes(0, 1))

    def positions(self) -> np.ndarray:
        """Global joint positions ``[T, J, 3]`` by forward kinematics."""
        return np.ascontiguousarray(self._joint_major_fk(leaf_rotations=False)[1].swapaxes(0, 1))

    def _joint_major_fk(self, leaf_rotations: bool) -> tuple[np.ndarray, np.ndarray]:
        """FK with joints on the first axis (``[J, T, ...]``).

        Each joint's block is then contiguous, so a rest offset is moved by one BLAS
        matrix-vector product instead of a strided einsum; positions alone skip the
        global rotations of leaf joints. Together faster than time-major.
        """
        t, j = self.rotations.shape[:2]
        parents, offsets = self.skeleton.parents, self.skeleton.offsets
        local = quat_to_matrix(np.ascontiguousarray(self.rotations.swapaxes(0, 1)))
        moved = None
        if self.local_translations is not None:
            moved = np.ascontiguousarray(self.joint_translations().swapaxes(0, 1))
        has_child = np.zeros(j, dtype=bool)
        has_child[parents[1:]] = True
        glob = np.empty_like(local)
        pos = np.empty((j, t, 3))
        for k, p in enumerate(parents):
            if p < 0:
                glob[k], pos[k] = local[k], self.root_translation
                continue
            if leaf_rotations or has_child[k]:
                np.matmul(glob[p], local[k], out=glob[k])
            if moved is None:
                step = (glob[p].reshape(-1, 3) @ offsets[k]).reshape(t, 3)
            else:
                step = np.einsum("tab,tb->ta", glob[p], moved[k])
            np.add(pos[p], step, out=pos[k])
        return glob, pos

    def end_site_positions(self) -> tuple[np.ndarray, list[int]]:
        """Global End Site positions ``[T, E, 3]`` and the joint each hangs from."""
        owners = sorted(self.skeleton.end_sites)
        glob, pos = self.forward_kinematics()
        if not owners:
            return np.zeros((self.num_frames, 0, 3)), []
        offs = np.stack([self.skeleton.end_sites[j] for j in owners])
        ends = pos[:, owners] + np.einsum("teab,eb->tea", glob[:, owners], offs)
        return ends, owners

    # -- time -----------------------------------------------------------------------------
    def resample(self, fps: float) -> Motion:
        """The same motion at another frame rate: slerp for rotations, linear for positions."""
        if not (fps > 0 and np.isfinite(fps)):  # checked first: the frame count needs it
            raise SemgestError(f"frame rate must be positive and finite, got {fps}")
        if abs(fps - self.fps) < 1e-9:
            return self.copy()
        if self.num_frames < 2:
            return Motion(
                self.skeleton, fps, self.root_translation, self.rotations, self.local_translations
            )
        t_old = np.arange(self.num_frames) / self.fps
        n_new = int(np.floor(t_old[-1] * fps + 1e-6)) + 1
        t_new = np.minimum(np.arange(n_new) / fps, t_old[-1])
        rots = np.empty((n_new, len(self.skeleton), 4))
        for k in range(len(self.skeleton)):
            rots[:, k] = Slerp(t_old, Rotation.from_quat(self.rotations[:, k]))(t_new).as_quat()
        root = _lerp(t_old, self.root_translation, t_new)
        lt = None
        if self.local_translations is not None:
            lt = _lerp(t_old, self.local_translations.reshape(self.num_frames, -1), t_new)
            lt = lt.reshape(n_new, len(self.skeleton), 3)
        return Motion(self.skeleton, fps, root, rots, lt)


def _lerp(t_old: np.ndarray, values: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t_new, t_old, values[:, c]) for c in range(values.shape[1])], 1)


def smooth_motion(motion: Motion, sigma_seconds: float) -> Motion:
    """A Gaussian low-pass over time (rotations as sign-aligned, renormalised quaternions,
    and the root path): removes frame-to-frame jitter, e.g. of a decoder that upsamples
    tokens, while a ``sigma_seconds`` of a few frames leaves gestures intact."""
    sigma = sigma_seconds * motion.fps
    if sigma <= 0 or motion.num_frames < 2:
        return motion
    q = motion.rotations.copy()
    # q and -q are one rotation: flip each frame to the hemisphere of the one before.
    dots = np.sum(q[1:] * q[:-1], axis=-1)
    signs = np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)
    q[1:] *= signs[..., None]
    q = gaussian_over_time(q, sigma)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    root = gaussian_over_time(motion.root_translation, sigma)
    local = motion.local_translations
    if local is not None:
        local = gaussian_over_time(local, sigma)
    return Motion(motion.skeleton, motion.fps, root, q, local)


def gaussian_over_time(x: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian low-pass along axis 0 (``sigma`` in frames, kernel cut at 4 sigma, edges
    held), as ``scipy.ndimage.gaussian_filter1d(mode="nearest")`` computes it; numpy only,
    because importing scipy.ndimage costs seconds on a busy machine."""
    radius = int(4.0 * sigma + 0.5)
    taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    taps /= taps.sum()
    padded = np.pad(x, [(radius, radius)] + [(0, 0)] * (x.ndim - 1), mode="edge")
    out = np.zeros(x.shape, dtype=np.result_type(x, np.float64))
    for k, w in enumerate(taps):
        out += w * padded[k:k + len(x)]
    return out
