"""Lifelike-motion statistics: each measure responds to what it names."""

from __future__ import annotations

import json

import numpy as np
import pytest

from semgest.cli import main
from semgest.eval.motion_stats import (
    MEASURES,
    compare_statistics,
    motion_statistics,
    statistics_table,
)
from semgest.motion.bvh import save_bvh
from semgest.motion.motion import Motion
from semgest.motion.rotations import axis_angle_to_quat
from semgest.motion.skeletons import default_skeleton


def _waving(amplitude_deg: float, seconds: float = 4.0, fps: float = 30.0,
            spine_deg: float = 0.0) -> Motion:
    """Both elbows flex back and forth at 1 Hz; the chest optionally sways."""
    sk = default_skeleton()
    n = round(seconds * fps)
    t = np.arange(n) / fps
    rot = np.zeros((n, len(sk), 4))
    rot[..., 3] = 1.0
    wave = np.radians(amplitude_deg) * np.sin(2 * np.pi * t)
    for side in ("Left", "Right"):
        rot[:, sk.index(side + "Shoulder")] = axis_angle_to_quat(
            np.stack([0 * t, 0 * t, np.full(n, -1.2 if side == "Left" else 1.2)], 1))
        rot[:, sk.index(side + "Elbow")] = axis_angle_to_quat(
            np.stack([0 * t, 0.9 + wave, 0 * t], 1))
    sway = np.radians(spine_deg) * np.sin(2 * np.pi * 0.5 * t)
    rot[:, sk.index("Chest")] = axis_angle_to_quat(np.stack([sway, 0 * t, 0 * t], 1))
    return Motion(sk, fps, np.tile(sk.offsets[0], (n, 1)), rot)


def test_bigger_motion_measures_faster_and_more_varied():
    small, large = motion_statistics(_waving(10.0)), motion_statistics(_waving(40.0))
    assert large["wrist_speed"] > 3.0 * small["wrist_speed"]
    assert large["pose_variety"] > 2.0 * small["pose_variety"]
    assert large["elbow_angle_range"] > 3.0 * small["elbow_angle_range"]
    assert small["head_speed"] == pytest.approx(0.0, abs=1e-6)
    assert small["legs_angular_speed"] == pytest.approx(0.0, abs=1e-6)


def test_a_swaying_spine_moves_the_head_and_a_still_pose_is_still():
    swaying = motion_statistics(_waving(0.0, spine_deg=5.0))
    still = motion_statistics(_waving(0.0))
    assert swaying["head_speed"] > 5.0 and swaying["spine_angular_speed"] > 3.0
    assert still["still_frames"] == 1.0 and swaying["wrist_speed"] > still["wrist_speed"]


def test_ratios_and_table_name_every_measure():
    ours, ref = motion_statistics(_waving(10.0)), motion_statistics(_waving(40.0))
    rows = compare_statistics(ours, ref)
    assert rows["wrist_speed"]["ratio"] == pytest.approx(ours["wrist_speed"] / ref["wrist_speed"])
    table = statistics_table(rows, ("ours.bvh", "ref.bvh"))
    for name in rows:
        assert MEASURES[name][1] in table
    assert "ref.bvh" in table and "ratio" in table


def test_eval_motion_cli(tmp_path, capsys):
    save_bvh(_waving(10.0), tmp_path / "a.bvh")
    save_bvh(_waving(40.0), tmp_path / "b.bvh")
    assert main(["eval", "motion", str(tmp_path / "a.bvh"), "--reference",
                 str(tmp_path / "b.bvh"), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["measures"]["wrist_speed"]["ratio"] < 0.5
    assert main(["eval", "motion", str(tmp_path / "missing.bvh")]) == 2
    assert "missing.bvh" in capsys.readouterr().err
