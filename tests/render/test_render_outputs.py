"""Files written by the renderer: MP4 with audio, contact sheets, PNG frames; atomicity."""

from __future__ import annotations

import re
import subprocess

import imageio_ffmpeg
import numpy as np
import pytest
import soundfile
from PIL import Image

from semgest.errors import SemgestError
from semgest.render import (
    FrameRenderer,
    render_contact_sheet,
    render_frames_to_pngs,
    render_video,
)


def _tone(path, seconds: float, rate: int = 16000):
    t = np.arange(int(seconds * rate)) / rate
    soundfile.write(path, (0.2 * np.sin(2 * np.pi * 440 * t)).astype(np.float32), rate)
    return path


def _probe(path) -> str:
    """ffmpeg's description of the file's streams (it exits 1: no output was asked for)."""
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)]
    return subprocess.run(cmd, capture_output=True, text=True).stderr


def _frames(path) -> int:
    return imageio_ffmpeg.count_frames_and_secs(str(path))[0]


def test_video_has_every_frame_and_an_audio_stream(humanoid, tmp_path):
    out = render_video(humanoid(frames=45), tmp_path / "clip.mp4",
                       audio=_tone(tmp_path / "a.wav", 2.0), size=(160, 160), progress=False)
    assert out == tmp_path / "clip.mp4"
    assert _frames(out) == 45  # the audio is longer: it is cut, the video is not
    probe = _probe(out)
    assert "Video: h264" in probe and "yuv420p" in probe and "160x160" in probe
    assert "Audio: aac" in probe
    minutes, seconds = re.search(r"Duration: \d+:(\d+):([\d.]+)", probe).groups()
    assert abs(60 * int(minutes) + float(seconds) - 1.5) < 0.05


def test_video_is_trimmed_to_shorter_audio(humanoid, tmp_path):
    out = render_video(humanoid(frames=60), tmp_path / "clip.mp4",
                       audio=_tone(tmp_path / "a.wav", 1.0), size=(96, 96), progress=False)
    assert _frames(out) == 30


def test_video_rate_is_capped_at_30_by_resampling(humanoid, tmp_path):
    out = render_video(humanoid(frames=61, fps=60.0), tmp_path / "clip.mp4", size=(96, 96),
                       progress=False)
    assert _frames(out) == 31
    assert "30 fps" in _probe(out)
    assert "Audio" not in _probe(out)


def test_compare_video_is_twice_as_wide(humanoid, tmp_path):
    out = render_video(humanoid(frames=8), tmp_path / "c.mp4", compare=humanoid(frames=8),
                       size=(97, 64), progress=False)
    assert "192x64" in _probe(out)  # odd sizes are made even for yuv420p


def test_missing_audio_raises_and_writes_nothing(humanoid, tmp_path):
    out = tmp_path / "out" / "clip.mp4"
    with pytest.raises(SemgestError, match="audio file not found") as info:
        render_video(humanoid(frames=5), out, audio=tmp_path / "nope.wav", progress=False)
    assert "nope.wav" in str(info.value)
    assert not out.exists() and not (tmp_path / "out").exists()


def test_unreadable_audio_raises(humanoid, tmp_path):
    bad = tmp_path / "bad.wav"
    bad.write_text("not audio")
    with pytest.raises(SemgestError, match="not a readable audio file"):
        render_video(humanoid(frames=5), tmp_path / "clip.mp4", audio=bad, progress=False)
    assert not (tmp_path / "clip.mp4").exists()


def test_unwritable_output_raises(humanoid, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file where a folder should be")
    with pytest.raises(SemgestError, match="cannot write") as info:
        render_video(humanoid(frames=5), blocker / "clip.mp4", progress=False)
    assert "clip.mp4" in str(info.value)
    with pytest.raises(SemgestError, match="is a folder"):
        render_video(humanoid(frames=5), tmp_path, progress=False)


def test_interrupted_render_leaves_no_file(humanoid, tmp_path, monkeypatch):
    real_render = FrameRenderer.render

    def interrupt_at_third(self, frame):
        if frame == 2:
            raise KeyboardInterrupt
        return real_render(self, frame)

    monkeypatch.setattr(FrameRenderer, "render", interrupt_at_third)
    with pytest.raises(KeyboardInterrupt):
        render_video(humanoid(frames=10), tmp_path / "clip.mp4", size=(64, 64), progress=False)
    assert list(tmp_path.iterdir()) == []


def test_contact_sheet_grid_and_labels(humanoid, tmp_path):
    motion = humanoid()
    with_labels = render_contact_sheet(motion, [0, 10, 20], tmp_path / "a.png", columns=2,
                                       tile_size=(100, 80))
    bare = render_contact_sheet(motion, [0, 10, 20], tmp_path / "b.png", columns=2,
                                labels=False, tile_size=(100, 80))
    a, b = Image.open(with_labels), Image.open(bare)
    assert a.width == b.width and 200 < a.width < 230  # two columns of 100 px and gaps
    assert 160 < b.height < a.height  # two rows; the labels add a band under each tile
    wide = Image.open(render_contact_sheet(motion, [0], tmp_path / "c.png", compare=motion,
                                           tile_size=(100, 80)))
    assert wide.width > 200
    assert [p.name for p in sorted(tmp_path.iterdir())] == ["a.png", "b.png", "c.png"]


def test_contact_sheet_rejects_empty_frames_and_bad_paths(humanoid, tmp_path):
    with pytest.raises(SemgestError, match="no frames"):
        render_contact_sheet(humanoid(), [], tmp_path / "a.png")
    (tmp_path / "f").write_text("")
    with pytest.raises(SemgestError, match="cannot write"):
        render_contact_sheet(humanoid(), [0], tmp_path / "f" / "a.png")


def test_frames_to_pngs(humanoid, tmp_path):
    paths = render_frames_to_pngs(humanoid(), [3, 7], tmp_path / "frames", size=(64, 48))
    assert [p.name for p in paths] == ["frame_000003.png", "frame_000007.png"]
    assert all(Image.open(p).size == (64, 48) for p in paths)


def test_real_seg_clip_video_with_audio(seg_dir, tmp_path):
    from semgest.motion import load_bvh

    motion = load_bvh(seg_dir / "bvh" / "FINGERS_FIVE-1.bvh").slice(0, 90)
    out = render_video(motion, tmp_path / "seg.mp4", audio=_tone(tmp_path / "a.wav", 3.0),
                       size=(128, 128), progress=False, captions=[(0.0, 1.0, "five")])
    assert _frames(out) == 45 and "Audio: aac" in _probe(out)
