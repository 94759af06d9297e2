"""What the FGD and SC motion encoders share: a network with its skeleton and feature
normalisation, saved as safetensors + JSON, and motion turned into its input features."""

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

WEIGHTS_FILE = "model.safetensors"
STATS_FILE = "feature_stats.safetensors"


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
        from semgest.tokenizer.tokenizer import skeleton_to_json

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
        from semgest.tokenizer.tokenizer import skeleton_from_json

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
        return self.stats.normalize(feats).astype(np.float32)
