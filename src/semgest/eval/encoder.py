"""What the FGD and SC motion encoders share: a network with its skeleton and feature
normalisation, saved as safetensors + JSON, and motion turned into its input features
(features that never moved in the training data held still, the rest clipped to
``MAX_ABS_Z`` standard deviations, so that motion of another corpus stays in range)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from semgest.config_io import CONFIG_FILE, load_weights, read_model_config, save_weights
from semgest.errors import SemgestError
from semgest.eval.data import on_default_skeleton, resampled
from semgest.io_utils import write_text_atomic
from semgest.motion.features import FeatureStats, feature_dims, motion_to_features
from semgest.motion.motion import Motion
from semgest.motion.skeleton import Skeleton
from semgest.tokenizer.tokenizer import skeleton_from_json, skeleton_to_json

WEIGHTS_FILE = "model.safetensors"
STATS_FILE = "feature_stats.safetensors"
# A feature whose training std is below this never moved in the encoder's data (legs and
# root height in our own data): it is held at the training mean, since the normalisation's
# 1e-4 floor would blow any movement of it up ~10^4-fold and swamp every other feature.
FROZEN_STD = 1e-3
# Normalised features are clipped here: our data reaches it once in ~3000 values, while
# motion from another corpus (BEAT2) exceeds it often, far outside what the encoder knows.
MAX_ABS_Z = 10.0


class MotionEncoder:
    """Subclasses name their ``CONFIG`` and ``NETWORK`` classes, ``FORMAT`` and ``KIND``
    (as messages say it); the network is built as ``NETWORK(config, feature_dims)``."""

    CONFIG: ClassVar[type]
    NETWORK: ClassVar[type]
    FORMAT: ClassVar[str]
    KIND: ClassVar[str]

    def __init__(self, config, skeleton: Skeleton, stats: FeatureStats, model=None,
                 meta: dict[str, Any] | None = None):
        dims = feature_dims(len(skeleton))
        if stats.mean.shape != (dims,):
            raise SemgestError(f"feature statistics have {stats.mean.shape[0]} dimensions, "
                               f"the skeleton needs {dims}")
        self.config, self.skeleton, self.stats = config, skeleton, stats
        self.model = model or self.NETWORK(config, dims)
        self.model.eval()
        self.meta = meta or {}

    def save_pretrained(self, directory: str | Path, extra: dict[str, Any] | None = None) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        save_weights(self.model, directory / WEIGHTS_FILE, self.FORMAT)
        self.stats.save(directory / STATS_FILE)
        meta = {**self.meta, **(extra or {}), "format": self.FORMAT,
                "config": self.config.to_dict(), "skeleton": skeleton_to_json(self.skeleton)}
        write_text_atomic(directory / CONFIG_FILE, json.dumps(meta, indent=1) + "\n")
        return directory

    @classmethod
    def from_pretrained(cls, directory: str | Path):
        directory = Path(directory)
        meta = read_model_config(directory, cls.FORMAT, cls.KIND)
        try:
            config = cls.CONFIG.from_dict(meta.pop("config"))
            skeleton = skeleton_from_json(meta.pop("skeleton"))
        except (KeyError, TypeError, ValueError) as exc:
            raise SemgestError(f"bad {cls.KIND} config ({exc})", directory / CONFIG_FILE) from None
        meta.pop("format")
        encoder = cls(config, skeleton, FeatureStats.load(directory / STATS_FILE), meta=meta)
        load_weights(encoder.model, directory / WEIGHTS_FILE)
        return encoder

    def features(self, motion: Motion) -> np.ndarray:
        """Normalised ``[T, F]`` float32 features at the encoder's frame rate."""
        if motion.skeleton.names != self.skeleton.names:
            motion = on_default_skeleton(motion)
            if motion.skeleton.names != self.skeleton.names:
                raise SemgestError(f"the motion's skeleton differs from the {self.KIND}'s")
        if motion.num_frames == 0:
            raise SemgestError(f"a motion without frames cannot go into the {self.KIND}")
        feats = motion_to_features(resampled(motion, self.config.fps))[0]
        return encoder_input(self.stats, feats)


def encoder_input(stats: FeatureStats, feats: np.ndarray) -> np.ndarray:
    """Raw ``[T, F]`` features normalised, frozen dimensions zeroed, clipped (float32): what
    the encoders read, in training and in scoring alike."""
    z = stats.normalize(feats)
    z[:, stats.std < FROZEN_STD] = 0.0
    return np.clip(z, -MAX_ABS_Z, MAX_ABS_Z).astype(np.float32)
