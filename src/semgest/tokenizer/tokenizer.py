"""``GestureTokenizer``: motion to body and hand tokens and back, saved as safetensors + JSON.

A saved model is a folder with ``config.json`` (network settings and skeleton),
``model.safetensors`` (weights and codebooks) and ``feature_stats.safetensors``; nothing in
it can run code when loaded.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from semgest.config_io import CONFIG_FILE, load_weights, read_model_config, save_weights
from semgest.errors import SemgestError
from semgest.io_utils import resolve_inside, write_text_atomic
from semgest.motion.bvh import MAX_JOINTS
from semgest.motion.features import (
    JOINT_DIMS,
    ROOT_DIMS,
    FeatureStats,
    RootOrigin,
    feature_dims,
    features_to_motion,
    joint_feature_columns,
    motion_to_features,
)
from semgest.motion.motion import Motion
from semgest.motion.skeleton import Skeleton
from semgest.tokenizer.config import TokenizerConfig
from semgest.tokenizer.model import PARTS, PartKinematics, TokenizerModel

FORMAT = "semgest.tokenizer.v1"
WEIGHTS_FILE = "model.safetensors"
STATS_FILE = "feature_stats.safetensors"
DECODE_WINDOW = 512  # token steps per decoder pass for long motion
DECODE_CONTEXT = 64  # steps of context on each side of a window


@dataclass
class Tokens:
    """Codes of one motion: ``body`` and ``hands`` are ``[R, L]`` integer arrays.

    ``num_frames`` (at ``fps``) crops the padding that made the motion a whole number of
    tokens; ``origin`` puts the decoded motion back where the original stood.
    """

    body: np.ndarray
    hands: np.ndarray
    num_frames: int
    fps: float
    origin: RootOrigin = field(default_factory=RootOrigin)

    def __len__(self) -> int:
        return int(self.body.shape[1])

    def to_dict(self) -> dict[str, Any]:
        o = self.origin
        return {"body": self.body.tolist(), "hands": self.hands.tolist(),
                "num_frames": self.num_frames, "fps": self.fps, "origin": [o.x, o.z, o.yaw]}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Tokens:
        return cls(np.asarray(d["body"], dtype=np.int64), np.asarray(d["hands"], dtype=np.int64),
                   int(d["num_frames"]), float(d["fps"]), RootOrigin(*d.get("origin", (0, 0, 0))))


# -- skeleton in JSON ------------------------------------------------------------------------
def skeleton_to_json(skeleton: Skeleton) -> dict[str, Any]:
    return {
        "names": skeleton.names,
        "parents": skeleton.parents.tolist(),
        "offsets": skeleton.offsets.tolist(),
        "channels": [list(c) for c in skeleton.channels],
        "end_sites": {str(j): v.tolist() for j, v in skeleton.end_sites.items()},
    }


def skeleton_from_json(d: dict[str, Any]) -> Skeleton:
    ends = {int(j): np.asarray(v, dtype=np.float64) for j, v in d.get("end_sites", {}).items()}
    return Skeleton(d["names"], d["parents"], d["offsets"], d["channels"], ends)


# -- which feature columns and joints belong to which part -----------------------------------
@dataclass(frozen=True)
class PartLayout:
    joints: list[int]  # skeleton joints of the part
    columns: np.ndarray  # their columns in the full feature vector
    has_root: bool  # the body also carries the four root features


def part_layouts(skeleton: Skeleton) -> dict[str, PartLayout]:
    body, fingers = skeleton.body_joints, skeleton.finger_joints
    if not fingers:
        raise SemgestError("the skeleton has no finger joints; the hand tokenizer needs them")
    body_cols = np.concatenate([np.arange(ROOT_DIMS), joint_feature_columns(body)])
    return {
        "body": PartLayout(body, body_cols, True),
        "hands": PartLayout(fingers, joint_feature_columns(fingers), False),
    }


def part_kinematics(skeleton: Skeleton, layout: PartLayout, stats: FeatureStats) -> PartKinematics:
    local = {j: i for i, j in enumerate(layout.joints)}
    parents = [local.get(int(skeleton.parents[j]), -1) for j in layout.joints]
    offsets = skeleton.offsets[layout.joints].copy()
    offsets[[i for i, j in enumerate(layout.joints) if skeleton.parents[j] < 0]] = 0.0
    start = ROOT_DIMS if layout.has_root else 0
    rot_columns = start + np.arange(6 * len(layout.joints))
    part_cols = layout.columns[rot_columns]
    return PartKinematics(parents, offsets, rot_columns, stats.mean[part_cols],
                          stats.std[part_cols])


class GestureTokenizer:
    """Body and hand residual VQ-VAEs with the feature normalisation and skeleton they need."""

    def __init__(self, config: TokenizerConfig, skeleton: Skeleton, stats: FeatureStats,
                 model: TokenizerModel | None = None):
        expected = feature_dims(len(skeleton))
        if stats.mean.shape != (expected,):
            raise SemgestError(f"feature statistics have {stats.mean.shape[0]} dimensions, "
                               f"the skeleton needs {expected}")
        self.config = config
        self.skeleton = skeleton
        self.stats = stats
        self.layouts = part_layouts(skeleton)
        self.model = model or TokenizerModel(
            config, len(self.layouts["body"].columns), len(self.layouts["hands"].columns)
        )
        self.model.eval()

    # -- persistence ---------------------------------------------------------------------------
    def save_pretrained(self, directory: str | Path, extra: dict[str, Any] | None = None) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        meta = {"format": FORMAT, "config": self.config.to_dict(),
                "skeleton": skeleton_to_json(self.skeleton), **(extra or {})}
        save_weights(self.model, directory / WEIGHTS_FILE, FORMAT)
        self.stats.save(directory / STATS_FILE)
        write_text_atomic(directory / CONFIG_FILE, json.dumps(meta, indent=1) + "\n")
        return directory

    @classmethod
    def from_pretrained(cls, directory: str | Path) -> GestureTokenizer:
        directory = Path(directory)
        meta = read_config(directory)
        config_path = directory / CONFIG_FILE
        try:
            config = TokenizerConfig.from_dict(meta["config"])
            if len(meta["skeleton"]["names"]) > MAX_JOINTS:
                raise ValueError(f"more than {MAX_JOINTS} joints")
            skeleton = skeleton_from_json(meta["skeleton"])
        except SemgestError as exc:
            raise SemgestError(exc.reason, config_path) from None
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            raise SemgestError(f"bad tokenizer config ({str(exc)[:200]})", config_path) from None
        stats = FeatureStats.load(resolve_inside(directory, STATS_FILE, "statistics file"))
        if not (np.isfinite(stats.mean).all() and np.isfinite(stats.std).all()):
            raise SemgestError("feature statistics hold NaN or infinite values",
                               directory / STATS_FILE)
        tok = cls(config, skeleton, stats)
        load_weights(tok.model, directory / WEIGHTS_FILE)
        return tok

    # -- features ------------------------------------------------------------------------------
    def kinematics(self, part: str) -> PartKinematics:
        return part_kinematics(self.skeleton, self.layouts[part], self.stats)

    def normalized_features(self, motion: Motion) -> tuple[np.ndarray, RootOrigin]:
        """Normalised ``[T, F]`` float32 features at the model's frame rate."""
        if motion.skeleton.names != self.skeleton.names:
            raise SemgestError("the motion's skeleton differs from the tokenizer's; retarget it "
                               "first (semgest.motion.retarget.to_default)")
        if motion.num_frames == 0:
            raise SemgestError("cannot tokenize a motion without frames")
        if abs(motion.fps - self.config.fps) > 1e-6:
            motion = motion.resample(self.config.fps)
        feats, origin = motion_to_features(motion)
        return self.stats.normalize(feats).astype(np.float32), origin

    def split_parts(self, feats: np.ndarray) -> dict[str, torch.Tensor]:
        """Full normalised features ``[..., T, F]`` -> per-part tensors ``[B, T, D]``."""
        x = torch.as_tensor(feats, dtype=torch.float32)
        x = x[None] if x.ndim == 2 else x
        return {p: x[..., torch.as_tensor(self.layouts[p].columns)] for p in PARTS}

    def pad(self, feats: np.ndarray) -> np.ndarray:
        """Hold the last frame until the length is a whole number of tokens."""
        d = self.config.downsample
        extra = math.ceil(len(feats) / d) * d - len(feats)
        return np.concatenate([feats, np.repeat(feats[-1:], extra, axis=0)]) if extra else feats

    # -- encode / decode -------------------------------------------------------------------
    @torch.no_grad()
    def encode_latents(self, motion: Motion) -> dict[str, np.ndarray]:
        """Pre-quantisation encoder outputs ``[L, C]`` per part."""
        feats, _ = self.normalized_features(motion)
        parts = self.split_parts(self.pad(feats))
        return {p: self.model.part(p).encoder(parts[p])[0].numpy() for p in PARTS}

    @torch.no_grad()
    def encode(self, motion: Motion) -> Tokens:
        feats, origin = self.normalized_features(motion)
        parts = self.split_parts(self.pad(feats))
        codes = {}
        for p in PARTS:
            net = self.model.part(p)
            _, c = net.quantize(net.encoder(parts[p]))
            codes[p] = c[0].T.numpy().astype(np.int64)  # [L, R] -> [R, L]
        return Tokens(codes["body"], codes["hands"], len(feats), self.config.fps, origin)

    @torch.no_grad()
    def latents(self, tokens: Tokens) -> dict[str, np.ndarray]:
        """Summed quantised vectors ``[L, C]`` per part (what the decoder reads)."""
        out = {}
        for p in PARTS:
            codes = np.asarray(getattr(tokens, p))
            self._check_codes(p, codes)
            idx = torch.as_tensor(codes.T[None], dtype=torch.long)
            out[p] = self.model.part(p).codes_to_latents(idx)[0].numpy()
        return out

    @torch.no_grad()
    def decode_latents(self, latents: dict[str, np.ndarray], num_frames: int | None = None,
                       origin: RootOrigin | None = None, *, adjust=None) -> Motion:
        """Motion from (possibly blended) latents ``[L, C]`` per part, at the model's fps.

        Decoded window by window (see :meth:`_windows`), each window turned into rotations
        before the next, so the float64 features and rotation matrices of only one window
        are alive at a time; the root path, which integrates over the whole motion, comes
        from its own few columns at the end. ``adjust(first, rotations)``, if given, may
        change each window's rotations ``[n, J, 4]`` (frames ``first..first+n-1``) in place
        before they are stored, the root joint's excepted (it is rebuilt from the path)."""
        frames = self._frames(latents, num_frames)
        rotations = np.empty((frames, len(self.skeleton), 4))
        root_columns = np.empty((frames, ROOT_DIMS + JOINT_DIMS))  # + the root joint's 6D
        for first, last, block in self._decoded_blocks(latents, frames):
            window = features_to_motion(block, self.skeleton, self.config.fps).rotations
            if adjust is not None:
                adjust(first, window)
            rotations[first:last] = window
            root_columns[first:last] = block[:, : ROOT_DIMS + JOINT_DIMS]
        root = features_to_motion(root_columns, self._root_skeleton, self.config.fps, origin)
        rotations[:, 0] = root.rotations[:, 0]
        return Motion(self.skeleton, self.config.fps, root.root_translation, rotations)

    @torch.no_grad()
    def decode_rotations(self, latents: dict[str, np.ndarray], num_frames: int | None,
                         spans: list[tuple[int, int]]):
        """``(first, rotations [n, J, 4])`` of each decode window that overlaps one of the
        frame ``spans`` ``[lo, hi)``, in order: equal to :meth:`decode_latents`'s rotations of
        those frames, the root joint's excepted. Only those windows are decoded."""
        frames = self._frames(latents, num_frames)

        def wanted(first: int, last: int) -> bool:
            return any(lo < last and first < hi for lo, hi in spans)

        for first, _, block in self._decoded_blocks(latents, frames, wanted):
            yield first, features_to_motion(block, self.skeleton, self.config.fps).rotations

    def _frames(self, latents: dict[str, np.ndarray], num_frames: int | None) -> int:
        lengths = {p: len(latents[p]) for p in PARTS}
        if lengths["body"] != lengths["hands"] or lengths["body"] == 0:
            raise SemgestError(f"body and hand latents need equal, non-zero lengths: {lengths}")
        n = lengths["body"] * self.config.downsample
        return min(n, num_frames) if num_frames else n

    def _decoded_blocks(self, latents: dict[str, np.ndarray], frames: int, wanted=None):
        """``(first, last, denormalised float64 features [last - first, F])`` per decode
        window (those that ``wanted(first, last)`` accepts), frames ``first..last-1``."""
        d, n = self.config.downsample, len(latents["body"])
        z = {p: torch.as_tensor(np.asarray(latents[p]), dtype=torch.float32) for p in PARTS}
        for start, stop, lo, hi in self._windows(n):
            first, last = start * d, min(frames, stop * d)
            if first >= last:
                break
            if wanted is not None and not wanted(first, last):
                continue
            block = np.zeros((last - first, len(self.stats.mean)))
            for p in PARTS:
                out = self.model.part(p).decoder(z[p][None, lo:hi])[0].numpy()
                block[:, self.layouts[p].columns] = out[(start - lo) * d:][: last - first]
            yield first, last, self.stats.denormalize(block)

    @staticmethod
    def _windows(n: int) -> list[tuple[int, int, int, int]]:
        """``(start, stop, lo, hi)`` token steps: the decoder reads ``[lo, hi)`` and keeps
        ``[start, stop)``. Windows of ``DECODE_WINDOW`` steps see ``DECODE_CONTEXT`` steps
        either side (beyond the decoder's local attention and convolutions), so memory stays
        bounded for any length and the result matches a single pass."""
        if n <= DECODE_WINDOW + 2 * DECODE_CONTEXT:
            return [(0, n, 0, n)]
        return [(a, min(n, a + DECODE_WINDOW), max(0, a - DECODE_CONTEXT),
                 min(n, a + DECODE_WINDOW + DECODE_CONTEXT)) for a in range(0, n, DECODE_WINDOW)]

    @property
    def _root_skeleton(self) -> Skeleton:
        """The skeleton's root alone: its features are the root path and the root's 6D."""
        sk = self.skeleton
        return Skeleton(sk.names[:1], [-1], sk.offsets[:1], sk.channels[:1])

    def decode(self, tokens: Tokens) -> Motion:
        return self.decode_latents(self.latents(tokens), tokens.num_frames, tokens.origin)

    def reconstruct(self, motion: Motion) -> Motion:
        return self.decode(self.encode(motion))

    def _check_codes(self, part: str, codes: np.ndarray) -> None:
        r, n = self.config.codebooks, self.config.codebook_size
        if codes.ndim != 2 or codes.shape[0] != r:
            raise SemgestError(f"{part} tokens have shape {codes.shape}, expected [{r}, L]")
        if codes.size and (codes.min() < 0 or codes.max() >= n):
            raise SemgestError(f"{part} tokens must lie in [0, {n})")


def read_config(directory: Path) -> dict[str, Any]:
    return read_model_config(directory, FORMAT, "tokenizer")
