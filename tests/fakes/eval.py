"""Procedural motion for the evaluation tests: arms that stop exactly at given times."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import soundfile as sf

from semgest.audio.transcript import Word, Words
from semgest.motion.motion import Motion
from semgest.motion.rotations import axis_angle_to_quat, quat_mul
from semgest.motion.skeletons import default_skeleton, neutral_pose

ARM_JOINTS = {"LeftShoulder": (0.0, 0.0, 1.0), "RightShoulder": (0.0, 0.0, -1.0),
              "LeftElbow": (0.0, 1.0, 0.0), "RightElbow": (0.0, -1.0, 0.0)}


def stop_motion(stops: np.ndarray, seconds: float, fps: float = 30.0, amplitude: float = 0.7,
                pose_offset: float = 0.0) -> Motion:
    """Arms swinging between two poses with a smoothstep, at rest exactly at ``stops``
    (seconds): the upper-body speed has its minima there and peaks half way between."""
    sk = default_skeleton()
    t = np.arange(round(seconds * fps)) / fps
    knots = np.unique(np.concatenate([[0.0], np.asarray(stops, float), [seconds + 1.0]]))
    seg = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
    u = (t - knots[seg]) / (knots[seg + 1] - knots[seg])
    smooth = u * u * (3 - 2 * u)
    sign = np.where(seg % 2 == 0, 1.0, -1.0)
    angle = pose_offset + amplitude * sign * (1 - 2 * smooth)
    rot = np.repeat(neutral_pose(sk)[None], len(t), axis=0)
    for name, axis in ARM_JOINTS.items():
        j = sk.index(name)
        q = axis_angle_to_quat(np.asarray(axis)[None] * angle[:, None])
        rot[:, j] = quat_mul(rot[:, j], q)
    root = np.tile(sk.offsets[0], (len(t), 1))
    return Motion(sk, fps, root, rot)


def click_wav(path: Path, times: np.ndarray, seconds: float, sr: int = 16000) -> Path:
    """Silence with short loud noise bursts at ``times``: their onsets are the beats."""
    y = np.random.default_rng(0).normal(0, 1e-3, round(seconds * sr)).astype(np.float32)
    burst = np.random.default_rng(1).normal(0, 0.5, round(0.03 * sr)).astype(np.float32)
    burst *= np.exp(-np.arange(len(burst)) / (0.008 * sr)).astype(np.float32)
    for t in times:
        a = round(t * sr)
        y[a:a + len(burst)] += burst[: len(y) - a]
    sf.write(path, y, sr)
    return path


def timed_words(sentences: list[str], seconds: float, lead: float = 0.2) -> Words:
    """Words spread evenly over the recording; sentence ends carry their full stop."""
    tokens = [w for s in sentences for w in s.split()]
    step = (seconds - 2 * lead) / len(tokens)
    return Words(Word(w, lead + k * step, lead + (k + 0.9) * step) for k, w in enumerate(tokens))


@dataclass
class FakeOptions:
    semantic: bool = True
    beat_snap: bool = True
    blend: bool = True
    seed: int = 0
    retriever: str = "local"
    id_scheme: str = "semantic"
    retriever_adapter: str | None = None


@dataclass
class FakeResult:
    motion: Motion
    tokens: object = None
    timeline: dict = field(default_factory=dict)


class FakeSynth:
    """``ours``: stops on the audio beats (+ seed jitter); without semantic alignment: stops
    shifted half a beat; naive indexer (a retriever adapter given): in between, while
    ``id_scheme`` alone changes nothing, as with the real fine-tuned retriever. Beats are
    read from a side table."""

    def __init__(self, beats: dict[str, np.ndarray], seconds: float, fps: float = 30.0):
        self.beats, self.seconds, self.fps, self.calls = beats, seconds, fps, []

    def __call__(self, audio, *, words=None, models=None, library=None, options=None, **_):
        self.calls.append((Path(audio).name, options))
        beats = self.beats[Path(audio).name]
        rng = np.random.default_rng(options.seed)
        gap = float(np.median(np.diff(beats)))
        shift = 0.0 if options.semantic else 0.5 * gap
        if options.semantic and options.retriever_adapter:  # only a naive adapter changes ids
            shift = 0.2 * gap
        stops = beats + shift + rng.normal(0, 0.02, len(beats))
        motion = stop_motion(stops, self.seconds, self.fps, 0.6 + 0.1 * rng.random())
        return FakeResult(motion, None, {"gestures": [{}] * (2 if options.semantic else 0)})


def naive_adapter_dir(path: Path, scheme: str = "naive") -> Path:
    """A retriever adapter folder as far as the evaluation reads it: its state file."""
    path.mkdir(parents=True, exist_ok=True)
    (path / "retriever.json").write_text(json.dumps({"step": 1, "config": {"scheme": scheme}}))
    return path


def bag_of_words(texts):
    """A stand-in for the frozen MiniLM text side: unit 384-d sums of hashed word vectors."""
    out = np.zeros((len(texts), 384), np.float32)
    for i, text in enumerate(texts):
        for word in text.lower().replace(".", " ").replace(",", " ").split():
            seed = int.from_bytes(hashlib.sha256(word.encode()).digest()[:4], "big")
            out[i] += np.random.default_rng(seed).normal(size=384).astype(np.float32)
        out[i] /= max(np.linalg.norm(out[i]), 1e-9)
    return out
