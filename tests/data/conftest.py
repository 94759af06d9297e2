"""Tiny BEAT, BEAT2 and ZEGGS datasets in their published layouts, written into tmp_path."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fakes.data import write_bvh, write_textgrid, write_wav
from fakes.skeleton import beat_like_skeleton, zeggs_like_skeleton


@pytest.fixture
def beat_dir(tmp_path) -> Path:
    """BEAT v0.2 layout: ``beat_english_v0.2.1/<speaker id>/<id>_<name>_<type>_<a>_<b>.*``."""
    root = tmp_path / "beat_english_v0.2.1"
    skeleton = beat_like_skeleton()
    clips = {"1": ["1_wayne_0_1_1", "1_wayne_0_66_66", "1_wayne_1_3_3"], "2": ["2_scott_0_2_2"]}
    for speaker, stems in clips.items():
        folder = root / speaker
        folder.mkdir(parents=True)
        for k, stem in enumerate(stems):
            write_bvh(folder / f"{stem}.bvh", skeleton, frames=40, fps=120.0, seed=k)
            write_wav(folder / f"{stem}.wav")
            write_textgrid(folder / f"{stem}.TextGrid")
            facial = {"names": ["jawOpen"], "frames": [{"weights": [0.1], "time": 0.0}]}
            (folder / f"{stem}.json").write_text(json.dumps(facial))
    return root


@pytest.fixture
def zeggs_dir(tmp_path) -> Path:
    """ZEGGS layout: ``original/001_Neutral_0_x_1_0.{bvh,wav}``, mirrored takes without audio."""
    root = tmp_path / "zeggs" / "original"
    root.mkdir(parents=True)
    skeleton = zeggs_like_skeleton()
    for k, stem in enumerate(["001_Neutral_0_x_1_0", "006_Sad_0_x_1_0"]):
        write_bvh(root / f"{stem}.bvh", skeleton, frames=30, fps=60.0, seed=k)
        write_wav(root / f"{stem}.wav")
    write_bvh(root / "001_Neutral_0_mirror_x_1_0.bvh", skeleton, frames=30, fps=60.0, seed=9)
    return root.parent


@pytest.fixture
def beat2_layout_dir(tmp_path) -> Path:
    """BEAT2's published folders: ``smplxflame_30/``, ``wave16k/``, ``textgrid/``."""
    root = tmp_path / "beat_english_v2.0.0"
    for sub in ("smplxflame_30", "wave16k", "textgrid", "weights"):
        (root / sub).mkdir(parents=True)
    rng = np.random.default_rng(0)
    for stem in ("2_scott_0_1_1", "2_scott_0_2_2"):
        np.savez(
            root / "smplxflame_30" / f"{stem}.npz",
            poses=rng.normal(scale=0.1, size=(45, 165)),
            trans=np.tile([0.0, 1.3, 0.0], (45, 1)),
            mocap_frame_rate=np.array(30),
        )
        write_wav(root / "wave16k" / f"{stem}.wav")
        write_textgrid(root / "textgrid" / f"{stem}.TextGrid")
    np.savez(root / "weights" / "stats.npz", mean=np.zeros(3))  # not a clip
    (root / "train_test_split.csv").write_text("id,type\n2_scott_0_1_1,test\n2_scott_0_2_2,train\n")
    return root
