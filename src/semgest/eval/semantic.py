"""Semantic Score (SC, after GestureDiffuCLIP): cosine similarity between a motion segment
and a text in a joint gesture-text space.

The text side is FROZEN: all-MiniLM-L6-v2 sentence embeddings (384-d, unit length,
:mod:`semgest.library.embedding`). We train only a motion encoder that maps a ~1.2 s
segment into that space, with a symmetric InfoNCE loss (CLIP-style, learnable temperature)
over batches of distinct gestures. Training pairs, for the default library:

* each clip's stroke window (``segment_seconds`` centred on the stroke, jittered) paired
  with one of its gesture's texts: the label, the description, the contextual meaning,
  their concatenation (:func:`semgest.library.embedding.gesture_text`), each example
  sentence, and each *training-split* sentence of the annotated corpus
  (:mod:`semgest.retrieval.corpus`) that the gesture is annotated on;
  augmented with the clip's left/right mirror image, time stretch (x0.8-1.25) and
  feature noise;
* optionally clips of other sources with a label in their metadata (SeG: label,
  description, contextual meaning, example; stroke from :mod:`semgest.library.strokes`).

Held out, for the report: whole gestures (``heldout_gesture_ratio``, chosen by a hash of
the id), one clip of every other gesture with two or more clips, and all dev/test corpus
sentences. The motion encoder is a stack of 1D convolutions over normalised motion features
(root + 6D rotation per joint, 30 fps), mean+max pooled, an MLP to 384, L2-normalised.

A segment longer than ``segment_seconds`` is scored by its best window (hop a quarter of a
window): a sentence carries at most a few semantic strokes, and the question SC asks is
whether the motion shows the meaning somewhere in the sentence. Saved like the other
models (``config.json``, ``model.safetensors``, ``feature_stats.safetensors``).

``semgest train sc-encoder --data SPEC -o DIR [--preset demo] [--max-minutes M]`` ->
:func:`train_sc_encoder` (``DEFAULT_SC_DATA`` = ``library`` when no data is given).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from semgest.config_io import DictConfig
from semgest.errors import SemgestError
from semgest.eval.data import (
    crop_or_hold,
    iter_clips,
    mirror_motion,
    resampled,
)
from semgest.eval.encoder import MotionEncoder, encoder_input
from semgest.io_utils import write_text_atomic
from semgest.library import load_library
from semgest.library.embedding import embed_texts, gesture_text
from semgest.library.strokes import detect_stroke
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.motion.motion import Motion
from semgest.motion.skeletons import default_skeleton
from semgest.retrieval.corpus import load_corpus
from semgest.training import (
    BaseTrainConfig,
    TrainState,
    TrainTask,
    resolve_preset,
    resumed_configs,
    run_training,
)

FORMAT = "semgest.sc_encoder.v1"
REPORT_FILE = "sc_report.json"
TEXT_DIM = 384


@dataclass(frozen=True)
class SCConfig(DictConfig):
    KIND = "semantic score encoder"

    fps: float = 30.0
    segment_seconds: float = 1.2
    width: int = 128
    layers: int = 3  # stride-2 conv stages
    kernel: int = 5
    dropout: float = 0.1
    text_dim: int = TEXT_DIM
    temperature: float = 0.07  # initial; learned

    @property
    def segment_frames(self) -> int:
        return max(2, round(self.segment_seconds * self.fps))


@dataclass(frozen=True)
class SCTrainConfig(BaseTrainConfig):
    """The shared fields are :class:`BaseTrainConfig`'s; only this stage's own fields and
    changed defaults are declared here. ``max_clips`` counts per part
    of the data spec."""

    batch_size: int = 48  # distinct gestures per batch
    max_steps: int = 3000
    learning_rate: float = 1e-3
    min_lr_ratio: float = 0.05
    warmup_steps: int = 50
    weight_decay: float = 1e-2
    jitter_seconds: float = 0.15  # random shift of the stroke window
    feature_noise: float = 0.05  # Gaussian noise on normalised features
    mirror_probability: float = 0.5  # left/right mirror image of the clip
    max_tempo_change: float = 1.25  # time stretch by a factor in [1/this, this]
    heldout_gesture_ratio: float = 0.1
    log_every: int = 25


@dataclass(frozen=True)
class SCPreset:
    model: SCConfig
    train: SCTrainConfig = field(default_factory=SCTrainConfig)


PRESETS: dict[str, SCPreset] = {
    "tiny": SCPreset(
        SCConfig(width=32, layers=2, kernel=3, dropout=0.0),
        SCTrainConfig(batch_size=8, max_steps=60, warmup_steps=5, learning_rate=3e-3,
                      log_every=10, checkpoint_every=1000, feature_noise=0.0),
    ),
    "demo": SCPreset(SCConfig(), SCTrainConfig()),
}


def get_preset(name: str, **train: Any) -> SCPreset:
    """A preset with training overrides (``None`` values are ignored)."""
    return resolve_preset(PRESETS, name, "SC", **train)


# -- the network ---------------------------------------------------------------------------
class MotionTextEncoder(nn.Module):
    """Normalised motion features ``[B, T, F]`` -> unit vectors ``[B, text_dim]``."""

    def __init__(self, config: SCConfig, input_dim: int):
        super().__init__()
        w, k = config.width, config.kernel
        layers: list[nn.Module] = [nn.Conv1d(input_dim, w, k, padding=k // 2), nn.GELU()]
        for _ in range(config.layers):
            layers += [nn.Conv1d(w, w, k, stride=2, padding=k // 2), nn.GroupNorm(8 if w % 8 == 0
                       else 1, w), nn.GELU()]
        self.convs = nn.Sequential(*layers)
        self.head = nn.Sequential(nn.Linear(2 * w, 2 * w), nn.GELU(), nn.Dropout(config.dropout),
                                  nn.Linear(2 * w, config.text_dim))
        self.log_scale = nn.Parameter(torch.tensor(math.log(1.0 / config.temperature)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.convs(x.transpose(1, 2))  # [B, W, T']
        pooled = torch.cat([h.mean(-1), h.amax(-1)], dim=-1)
        return F.normalize(self.head(pooled), dim=-1)


def info_nce(motion: torch.Tensor, text: torch.Tensor, log_scale: torch.Tensor) -> torch.Tensor:
    """Symmetric InfoNCE of matched rows; the scale is clamped as CLIP does (max 100)."""
    logits = motion @ text.T * log_scale.clamp(max=math.log(100.0)).exp()
    target = torch.arange(len(motion))
    return 0.5 * (F.cross_entropy(logits, target) + F.cross_entropy(logits.T, target))


# -- the encoder with its normalisation ----------------------------------------------------
class SemanticScorer(MotionEncoder):
    CONFIG = SCConfig
    NETWORK = MotionTextEncoder
    FORMAT = FORMAT
    KIND = "SC encoder"

    def windows(self, feats: np.ndarray) -> np.ndarray:
        """``[W, segment_frames, F]``: the whole segment held/cropped, or sliding windows."""
        n = self.config.segment_frames
        if len(feats) <= n:
            start = (len(feats) - n) // 2
            return crop_or_hold(feats, start, n)[None]
        hop = max(1, n // 4)
        starts = list(range(0, len(feats) - n + 1, hop))
        if starts[-1] != len(feats) - n:
            starts.append(len(feats) - n)
        return np.stack([feats[s:s + n] for s in starts])

    @torch.no_grad()
    def embed_windows(self, windows: np.ndarray) -> np.ndarray:
        self.model.eval()
        return self.model(torch.from_numpy(np.ascontiguousarray(windows))).numpy()

    def embed_motion(self, motion: Motion) -> np.ndarray:
        """``[W, 384]`` unit vectors of the segment's windows."""
        return self.embed_windows(self.windows(self.features(motion)))

    def score_embedded(self, motion_vectors: np.ndarray, text_vector: np.ndarray) -> float:
        return float(np.max(motion_vectors @ text_vector))


def embed_text(texts: Sequence[str]) -> np.ndarray:
    return embed_texts(list(texts))


def semantic_score(encoder: SemanticScorer | str | Path, motion_segment: Motion,
                   text: str) -> float:
    """SC in [-1, 1]: cosine of the segment's (best window's) embedding and the text's."""
    if not isinstance(encoder, SemanticScorer):
        encoder = SemanticScorer.from_pretrained(encoder)
    return encoder.score_embedded(encoder.embed_motion(motion_segment), embed_text([text])[0])


def semantic_scores(encoder: SemanticScorer, segments: Sequence[Motion],
                    texts: Sequence[str]) -> np.ndarray:
    """SC of each (segment, text) pair, texts embedded in one batch."""
    if len(segments) != len(texts):
        raise SemgestError(f"{len(segments)} segments but {len(texts)} texts")
    if not segments:
        return np.zeros(0)
    vectors = embed_text(texts)
    return np.array([encoder.score_embedded(encoder.embed_motion(m), v)
                     for m, v in zip(segments, vectors, strict=True)])


# -- training data -------------------------------------------------------------------------
@dataclass
class GestureClip:
    """A clip's raw features at the encoder's rate and the stroke window's start frame."""

    name: str
    gesture: str
    feats: np.ndarray
    start: int
    mirrored: np.ndarray | None = None  # the mirror image's features (augmentation)
    source: str = ""  # the part of the data spec it came from


@dataclass
class GestureTexts:
    gesture: str
    train: list[str]
    heldout: list[str]  # dev/test corpus sentences (never trained on)
    description: str  # gesture_text(label, description, meaning)


def _heldout_gesture(gesture: str, ratio: float, seed: int) -> bool:
    digest = hashlib.sha256(f"{seed}/{gesture}".encode()).digest()
    return int.from_bytes(digest[:4], "big") / 2**32 < ratio


def _stroke_start(motion: Motion, stroke: tuple[float, float] | None, cfg: SCConfig) -> int:
    if stroke is None:
        stroke = detect_stroke(motion).stroke
    centre = motion.seconds / 2 if stroke is None else 0.5 * (stroke[0] + stroke[1])
    return round((centre - cfg.segment_seconds / 2) * cfg.fps)


def gesture_text_of(gesture) -> str:
    """The description text of a library gesture (label + description + meaning)."""
    return gesture_text(gesture.label, gesture.description, gesture.meaning)


def _library_texts(library) -> dict[str, GestureTexts]:
    texts: dict[str, GestureTexts] = {}
    for g in library.gestures:
        desc = gesture_text(g.label, g.description, g.meaning)
        train = [g.label.lower(), g.description, g.meaning, desc, *g.examples]
        texts[g.id] = GestureTexts(g.id, train, [], desc)
    try:
        corpus = load_corpus(gesture_ids=set(texts))
    except SemgestError:
        corpus = []  # another library: its own example sentences only
    for example in corpus:
        for _, gid in example.gestures:
            bucket = texts[gid].train if example.split == "train" else texts[gid].heldout
            if example.text not in bucket:
                bucket.append(example.text)
    return texts


def _meta_texts(meta: dict[str, Any]) -> GestureTexts | None:
    label = meta.get("label")
    if not label:
        return None

    desc = str(meta.get("description") or label)
    meaning = str(meta.get("contextual_meaning") or meta.get("meaning") or desc)
    train = [str(label).lower(), desc, meaning, gesture_text(str(label), desc, meaning)]
    if meta.get("example"):
        train.append(str(meta["example"]))
    return GestureTexts(str(label), train, [], gesture_text(str(label), desc, meaning))


def load_sc_data(spec: str, cfg: SCConfig, max_clips: int | None = None
                 ) -> tuple[list[GestureClip], dict[str, GestureTexts]]:
    """Clips with their stroke windows and every gesture's texts (see the module doc)."""
    clips: list[GestureClip] = []
    texts: dict[str, GestureTexts] = {}
    libraries: dict[str, Any] = {}
    for clip in iter_clips(spec, max_clips):
        if "gesture" in clip.meta:  # a library clip
            source = clip.meta["source"]
            if source not in libraries:
                path = source.partition(":")[2] or None
                libraries[source] = load_library(path)
                texts.update(_library_texts(libraries[source]))
            gesture = clip.meta["gesture"]
            stroke = clip.meta.get("stroke")
        else:
            gt = _meta_texts(clip.meta)
            if gt is None:
                continue  # no label: nothing to pair it with
            gesture = f"{clip.meta['source']}/{gt.gesture}"
            gt.gesture = gesture
            if gesture in texts:
                texts[gesture].train.extend(t for t in gt.train if t not in texts[gesture].train)
            else:
                texts[gesture] = gt
            stroke = None
        motion = resampled(clip.motion, cfg.fps)
        feats = motion_to_features(motion)[0].astype(np.float32)
        mirrored = motion_to_features(mirror_motion(motion))[0].astype(np.float32)
        clips.append(GestureClip(clip.name, gesture, feats, _stroke_start(motion, stroke, cfg),
                                 mirrored, str(clip.meta.get("source", ""))))
    if not clips:
        raise SemgestError(f"{spec!r} has no clips with gesture labels to train on")
    return clips, texts


def split_sc_data(clips: list[GestureClip], ratio: float, seed: int) -> dict[str, list[int]]:
    """Clip indices: ``train``, ``heldout_clips`` (unseen clips of trained gestures) and
    ``heldout_gestures`` (clips of gestures never trained on)."""
    by_gesture: dict[str, list[int]] = {}
    for i, c in enumerate(clips):
        by_gesture.setdefault(c.gesture, []).append(i)
    out: dict[str, list[int]] = {"train": [], "heldout_clips": [], "heldout_gestures": []}
    for gesture, idx in sorted(by_gesture.items()):
        if _heldout_gesture(gesture, ratio, seed) and len(by_gesture) > 2:
            out["heldout_gestures"] += idx
        elif len(idx) >= 2:
            out["train"] += idx[:-1]
            out["heldout_clips"].append(idx[-1])
        else:
            out["train"] += idx
    if not out["train"]:
        raise SemgestError("no training clips left after holding some out")
    return out


class PairSampler:
    """Batches of distinct gestures: a jittered stroke window and one text embedding each."""

    def __init__(self, clips: list[GestureClip], indices: list[int], text_vectors: dict[str,
                 np.ndarray], cfg: SCConfig, tcfg: SCTrainConfig, stats: FeatureStats):
        self.cfg, self.tcfg = cfg, tcfg
        self.windows = {}
        self.by_gesture: dict[str, list[int]] = {}
        for i in indices:
            g = clips[i].gesture
            if g in text_vectors and len(text_vectors[g]):
                self.by_gesture.setdefault(g, []).append(i)
        self.gestures = sorted(self.by_gesture)
        if len(self.gestures) < 2:
            raise SemgestError("need at least two gestures with texts to train the SC encoder")
        self.clips = clips
        self.normed = {i: encoder_input(stats, clips[i].feats) for i in indices}
        self.mirrored = {i: encoder_input(stats, clips[i].mirrored)
                         for i in indices if clips[i].mirrored is not None}
        self.text_vectors = text_vectors

    def batch(self, step: int) -> tuple[torch.Tensor, torch.Tensor]:
        rng = np.random.default_rng([self.tcfg.seed, step])
        size = min(self.tcfg.batch_size, len(self.gestures))
        picks = rng.choice(len(self.gestures), size=size, replace=False)
        n, jitter = self.cfg.segment_frames, round(self.tcfg.jitter_seconds * self.cfg.fps)
        xs, ts = [], []
        for p in picks:
            g = self.gestures[p]
            i = self.by_gesture[g][rng.integers(len(self.by_gesture[g]))]
            start = self.clips[i].start + int(rng.integers(-jitter, jitter + 1))
            source = self.normed[i]
            if i in self.mirrored and rng.random() < self.tcfg.mirror_probability:
                source = self.mirrored[i]
            tempo = float(np.exp(rng.uniform(-1, 1) * np.log(self.tcfg.max_tempo_change)))
            centre = start + n / 2
            frames = np.round(centre + (np.arange(n) - n / 2) * tempo).astype(np.int64)
            x = source[np.clip(frames, 0, len(source) - 1)]
            if self.tcfg.feature_noise:
                x = x + rng.normal(0, self.tcfg.feature_noise, x.shape).astype(np.float32)
            xs.append(x)
            vecs = self.text_vectors[g]
            ts.append(vecs[rng.integers(len(vecs))])
        return torch.from_numpy(np.stack(xs)), torch.from_numpy(np.stack(ts))


# -- evaluation of the encoder itself ------------------------------------------------------
def stroke_window(clip: GestureClip, stats: FeatureStats, cfg: SCConfig) -> np.ndarray:
    return crop_or_hold(encoder_input(stats, clip.feats), clip.start,
                        cfg.segment_frames)


def matched_vs_mismatched(scorer: SemanticScorer, clips: list[GestureClip], indices: list[int],
                          texts: dict[str, GestureTexts], seed: int = 0) -> dict[str, Any]:
    """SC of each held-out clip with its own gesture's texts vs. other gestures' texts.

    Per text kind: ``description`` (label + description + meaning) and ``sentence`` (its
    held-out corpus sentences, where there are any). Also top-1/top-5 retrieval of the
    right gesture description among all gestures' (chance = 1/number of gestures).
    """
    indices = [i for i in indices if clips[i].gesture in texts]
    if not indices:
        return {"clips": 0}
    rng = np.random.default_rng(seed)
    gestures = sorted(texts)
    desc = embed_text([texts[g].description for g in gestures])
    g_index = {g: k for k, g in enumerate(gestures)}
    windows = np.stack([stroke_window(clips[i], scorer.stats, scorer.config) for i in indices])
    emb = scorer.embed_windows(windows)
    sims = emb @ desc.T  # [clips, gestures]
    own = np.array([g_index[clips[i].gesture] for i in indices])
    matched = sims[np.arange(len(indices)), own]
    others = np.array([rng.choice([k for k in range(len(gestures)) if k != o]) for o in own])
    mismatched = sims[np.arange(len(indices)), others]
    rank = (sims > matched[:, None]).sum(1)
    out: dict[str, Any] = {
        "clips": len(indices), "gestures": len({clips[i].gesture for i in indices}),
        "candidates": len(gestures),
        "description": _pair_summary(matched, mismatched),
        "top1": float(np.mean(rank == 0)), "top5": float(np.mean(rank < 5)),
    }
    sent_m, sent_x = [], []
    pool = [(g, s) for g in gestures for s in texts[g].heldout]
    if pool:
        pool_vecs = embed_text([s for _, s in pool])
        by_g: dict[str, list[int]] = {}
        for k, (g, _) in enumerate(pool):
            by_g.setdefault(g, []).append(k)
        for row, i in enumerate(indices):
            g = clips[i].gesture
            mine = by_g.get(g, [])
            theirs = [k for k, (h, _) in enumerate(pool) if h != g]
            if not mine or not theirs:
                continue
            sent_m += [float(emb[row] @ pool_vecs[k]) for k in mine]
            sent_x += [float(emb[row] @ pool_vecs[k]) for k in rng.choice(theirs, len(mine))]
    if sent_m:
        out["sentence"] = _pair_summary(np.array(sent_m), np.array(sent_x))
    return out


def _pair_summary(matched: np.ndarray, mismatched: np.ndarray) -> dict[str, float]:
    return {"matched_mean": float(matched.mean()), "matched_std": float(matched.std()),
            "mismatched_mean": float(mismatched.mean()),
            "mismatched_std": float(mismatched.std()),
            "pairs": len(matched),
            "separation": float(matched.mean() - mismatched.mean())}


# -- training -----------------------------------------------------------------------------
DEFAULT_SC_DATA = "library"


class SCTask(TrainTask):
    """InfoNCE between stroke windows and frozen text embeddings; the report at the end."""

    name = "sc-encoder"

    def __init__(self, spec: str, preset: str, run: SCPreset, max_steps: int | None = None):
        self.spec, self.preset, self.run, self.max_steps = spec, preset, run, max_steps

    def configure(self, checkpoint: Path | None) -> None:
        if checkpoint is not None:
            self.run = SCPreset(*resumed_configs(checkpoint, SCConfig, SCTrainConfig,
                                                 self.max_steps))
        self.config = self.run.train

    def build(self, checkpoint: Path | None) -> None:
        cfg, tcfg = self.run.model, self.run.train
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.clips, self.texts = load_sc_data(self.spec, cfg, tcfg.max_clips)
        clips = self.clips
        self.split = split = split_sc_data(clips, tcfg.heldout_gesture_ratio, tcfg.seed)
        stats = FeatureStats.fit([f for i in split["train"]
                                  for f in (clips[i].feats, clips[i].mirrored) if f is not None])
        self.scorer = SemanticScorer(cfg, default_skeleton(), stats)
        self.model = self.scorer.model
        if checkpoint is not None:
            trained = SemanticScorer.from_pretrained(checkpoint)
            self.model.load_state_dict(trained.model.state_dict())
        self.sampler = PairSampler(clips, split["train"], self._text_vectors(), cfg, tcfg,
                                   stats)
        self.extra = {"data": self.spec, "preset": self.preset, "train": tcfg.to_dict(),
                      "split": {name: sorted({clips[i].name for i in idx})
                                for name, idx in split.items()}}

    def _text_vectors(self) -> dict[str, np.ndarray]:
        """The training gestures' text embeddings, embedded in one batch."""
        gestures = sorted({self.clips[i].gesture for i in self.split["train"]})
        vecs = embed_text([t for g in gestures for t in self.texts[g].train])
        out, k = {}, 0
        for g in gestures:
            out[g] = vecs[k:k + len(self.texts[g].train)]
            k += len(self.texts[g].train)
        return out

    def batch(self, step: int) -> tuple[torch.Tensor, torch.Tensor]:
        return self.sampler.batch(step)

    def loss(self, batch: tuple[torch.Tensor, torch.Tensor]
             ) -> tuple[torch.Tensor, dict[str, Any]]:
        x, t = batch
        loss = info_nce(self.net(x), t, self.model.log_scale)
        return loss, {"scale": round(float(self.model.log_scale.detach().exp()), 3)}

    def progress(self, record: dict[str, Any]) -> dict[str, str]:
        return {"loss": f"{record['loss']:.3f}"}

    def save_model(self, folder: Path, state: TrainState) -> None:
        self.scorer.save_pretrained(folder, {**self.extra, "step": state.step})

    def export(self, out_dir: Path, state: TrainState) -> None:
        report = self.report(state.step)
        write_text_atomic(out_dir / REPORT_FILE, json.dumps(report, indent=1) + "\n")
        self.scorer.save_pretrained(out_dir, {
            **self.extra, "step": state.step,
            "report": {k: v for k, v in report.items() if k != "train"}})

    def report(self, step: int) -> dict[str, Any]:
        """Matched vs. mismatched SC per split (and per data source, with several)."""
        clips, texts, seed = self.clips, self.texts, self.config.seed
        report: dict[str, Any] = {"step": step}
        sources = sorted({c.source for c in clips})
        for name, idx in self.split.items():
            report[name] = matched_vs_mismatched(self.scorer, clips, idx, texts, seed)
            if len(sources) > 1:
                report[name]["by_source"] = {
                    src: matched_vs_mismatched(self.scorer, clips,
                                               [i for i in idx if clips[i].source == src],
                                               texts, seed) for src in sources}
        return report


def train_sc_encoder(spec: str, out_dir: str | Path, preset: str = "demo", *,
                     max_minutes: float | None = None, max_steps: int | None = None,
                     max_clips: int | None = None, seed: int | None = None,
                     resume: bool = False, progress: bool = True) -> Path:
    """Train the SC motion encoder on ``spec`` (``library`` = the default library, e.g.
    ``library,seg:../shared/data/seg``) against frozen MiniLM text embeddings into ``out_dir``.

    Writes the encoder folder, ``train_log.jsonl`` and ``sc_report.json`` (matched vs.
    mismatched SC on held-out clips and held-out gestures); returns ``out_dir``.
    """
    run = get_preset(preset, max_steps=max_steps, max_clips=max_clips, seed=seed)
    return run_training(SCTask(spec, preset, run, max_steps), out_dir, resume=resume,
                        max_minutes=max_minutes, progress=progress)
