"""Reconstruction quality of a trained tokenizer on a split of a dataset, and code usage.

Metrics (one JSON object): ``mpjpe_body_cm`` (body joints, root-relative), ``mpjpe_hands_cm``
(finger joints in their wrist's frame, so only the hand network's error counts),
both with the reconstructed rotations posed on the clip's own skeleton, so that a clip
whose bones differ in length from the tokenizer's counts only the rotations' error
(``mpjpe_body_own_bones_cm`` / ``mpjpe_hands_own_bones_cm``: posed on the tokenizer's),
``angle_error_deg`` (geodesic, all joints' local rotations), ``jitter_ratio`` (mean jerk of
the reconstruction over that of the ground truth), and per part and level ``perplexity``
and ``dead_codes`` (fraction of a codebook never used on the split); ``dead_codes_training``
is the same from the codebooks' own usage averages over the last training batches.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from semgest.data import open_dataset
from semgest.errors import SemgestError
from semgest.motion.motion import Motion
from semgest.motion.rotations import quat_angle_deg
from semgest.render import even_frames, render_contact_sheet, render_video
from semgest.tokenizer.model import PARTS
from semgest.tokenizer.tokenizer import GestureTokenizer, read_config
from semgest.tokenizer.upkeep import windows_dead_fraction

SPLITS = ("dev", "train", "all")


def wrist_frame_fingers(motion: Motion) -> np.ndarray:
    """Finger joint positions ``[T, F, 3]`` in the frame of the wrist they hang from."""
    sk = motion.skeleton
    glob, pos = motion.forward_kinematics()
    fingers = sk.finger_joints
    wrists = [_wrist_of(sk, j) for j in fingers]
    offset = pos[:, fingers] - pos[:, wrists]
    return np.einsum("tjba,tjb->tja", glob[:, wrists], offset)


def _wrist_of(skeleton, joint: int) -> int:
    mask = skeleton.finger_mask
    while mask[joint]:
        joint = int(skeleton.parents[joint])
    return joint


def mean_jerk(positions: np.ndarray, fps: float) -> tuple[float, int]:
    """Sum of jerk magnitudes (cm/s^3) and how many were summed."""
    if len(positions) < 4:
        return 0.0, 0
    jerk = np.diff(positions, n=3, axis=0) * fps**3
    norms = np.linalg.norm(jerk, axis=-1)
    return float(norms.sum()), int(norms.size)


class Metrics:
    """Running sums over clips; every average is over all frames of the split."""

    def __init__(self, codebooks: int, codebook_size: int):
        self.sums: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self.codes = {p: np.zeros((codebooks, codebook_size), dtype=np.int64) for p in PARTS}

    def add(self, key: str, total: float, count: int) -> None:
        self.sums[key] = self.sums.get(key, 0.0) + total
        self.counts[key] = self.counts.get(key, 0) + count

    def mean(self, key: str) -> float:
        return self.sums[key] / max(self.counts[key], 1)

    def add_clip(self, gt: Motion, rec: Motion, tokens) -> None:
        posed = on_skeleton(rec, gt.skeleton)
        for suffix, motion in (("", posed), ("_own_bones", rec)):
            self.add_positions(gt, motion, suffix)
        angles = quat_angle_deg(gt.rotations, rec.rotations)
        self.add("angle", float(angles.sum()), angles.size)
        root = np.linalg.norm(gt.root_translation - rec.root_translation, axis=-1)
        self.add("root", float(root.sum()), root.size)
        self.add("jerk_gt", *mean_jerk(gt.positions(), gt.fps))
        self.add("jerk_rec", *mean_jerk(rec.positions(), rec.fps))
        for p in PARTS:
            codes = getattr(tokens, p)
            for level, row in enumerate(codes):
                self.codes[p][level] += np.bincount(row, minlength=self.codes[p].shape[1])

    def add_positions(self, gt: Motion, rec: Motion, suffix: str) -> None:
        body = gt.skeleton.body_joints[1:]  # the root is the reference point
        rel_gt = gt.positions() - gt.root_translation[:, None]
        rel_rec = rec.positions() - rec.root_translation[:, None]
        err = np.linalg.norm(rel_gt[:, body] - rel_rec[:, body], axis=-1)
        self.add("body" + suffix, float(err.sum()), err.size)
        hands = np.linalg.norm(wrist_frame_fingers(gt) - wrist_frame_fingers(rec), axis=-1)
        self.add("hands" + suffix, float(hands.sum()), hands.size)

    def summary(self) -> dict[str, Any]:
        return {
            "mpjpe_body_cm": self.mean("body"),
            "mpjpe_hands_cm": self.mean("hands"),
            "mpjpe_body_own_bones_cm": self.mean("body_own_bones"),
            "mpjpe_hands_own_bones_cm": self.mean("hands_own_bones"),
            "angle_error_deg": self.mean("angle"),
            "root_error_cm": self.mean("root"),
            "jitter_ratio": self.mean("jerk_rec") / max(self.mean("jerk_gt"), 1e-12),
            "perplexity": {p: [perplexity(c) for c in self.codes[p]] for p in PARTS},
            "dead_codes": {p: [float((c == 0).mean()) for c in self.codes[p]] for p in PARTS},
        }


def on_skeleton(motion: Motion, skeleton) -> Motion:
    """``motion``'s rotations and root path posed on ``skeleton`` (same joints, own bones)."""
    if list(skeleton.names) != list(motion.skeleton.names):
        return motion
    return Motion(skeleton, motion.fps, motion.root_translation, motion.rotations)


def perplexity(counts: np.ndarray) -> float:
    p = counts[counts > 0] / max(counts.sum(), 1)
    return float(np.exp(-(p * np.log(p)).sum())) if p.size else 0.0


def split_names(model_dir: Path, split: str) -> set[str] | None:
    """Clip names of a split saved with the model; None for ``all``."""
    if split not in SPLITS:
        raise SemgestError(f"split must be one of {SPLITS}, got {split!r}")
    if split == "all":
        return None
    saved = read_config(model_dir).get("split")
    if not saved or split not in saved:
        raise SemgestError(f"the model has no saved {split!r} split; use --split all",
                           model_dir)
    return set(saved[split])


def clips_of_split(data: str, names: set[str] | None, max_clips: int | None) -> Iterator:
    dataset = open_dataset(data)
    sources = [s for s in dataset.sources if names is None or s.meta.get("name") in names]
    if not sources:
        raise SemgestError(f"no clip of the split is in {data}; was the model trained on it?")
    for source in sources[:max_clips] if max_clips else sources:
        yield dataset.load(source)


def evaluate_tokenizer(
    model: str | Path, data: str, split: str = "dev", *, max_clips: int | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Metrics of ``model`` on ``split`` of ``data`` as one JSON-ready dict.

    CLI: ``semgest eval tokenizer --model DIR --data SPEC [--split dev] --json`` maps to
    ``evaluate_tokenizer(DIR, SPEC, split)``; print ``json.dumps`` of the result.
    """
    model = Path(model)
    tok = GestureTokenizer.from_pretrained(model)
    metrics = Metrics(tok.config.codebooks, tok.config.codebook_size)
    clips = frames = 0
    for clip in tqdm(clips_of_split(data, split_names(model, split), max_clips),
                     desc="evaluating", unit="clip", disable=not progress):
        gt = clip.motion.resample(tok.config.fps)
        tokens = tok.encode(gt)
        metrics.add_clip(gt, tok.decode(tokens), tokens)
        clips, frames = clips + 1, frames + gt.num_frames
    return {"model": str(model), "data": data, "split": split, "clips": clips,
            "frames": frames, **metrics.summary(), "dead_codes_training": training_dead_codes(tok)}


def training_dead_codes(tok: GestureTokenizer) -> dict[str, list[float]]:
    """Per level, the fraction of codes training would now replace as dead: those whose
    moving-average usage during training fell below ``dead_code_ratio`` x the mean (usage
    as the config's ``dead_code_rule`` counts it)."""
    out = {}
    for p in PARTS:
        upkeep = tok.model.part(p).upkeep
        if upkeep is not None:
            out[p] = windows_dead_fraction(upkeep)
            continue
        sizes = [layer._codebook.cluster_size.flatten()
                 for layer in tok.model.part(p).quantizer.layers]
        ratio = tok.config.dead_code_ratio
        out[p] = [float((c < c.mean() * ratio).float().mean()) for c in sizes]
    return out


def render_comparison(model: str | Path, motion: Motion, png: str | Path,
                      video: str | Path | None = None, frames: int = 12) -> Path:
    """Contact sheet (and optionally an MP4) of ground truth beside its reconstruction."""
    tok = GestureTokenizer.from_pretrained(model)
    gt = motion.resample(tok.config.fps)
    rec = tok.reconstruct(gt)
    labels = ("ground truth", "reconstruction")
    out = render_contact_sheet(gt, even_frames(gt, frames), png, compare=rec, view="upper",
                               panel_labels=labels)
    if video is not None:
        render_video(gt, video, compare=rec, view="upper", labels=labels, progress=False)
    return out
