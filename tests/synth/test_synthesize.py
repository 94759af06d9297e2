"""The synthesis pipeline end to end on tiny untrained models and a fake retriever."""

from __future__ import annotations

import json

import numpy as np
import pytest
import soundfile as sf

from fakes.synth import WORDS
from semgest.errors import SemgestError
from semgest.generator import GestureGenerator
from semgest.generator.config import GeneratorConfig
from semgest.motion.bvh import load_bvh
from semgest.motion.gltf import load_glb
from semgest.synth.models import load_models
from semgest.synth.options import SynthOptions
from semgest.synth.outputs import write_outputs
from semgest.synth.run import synthesize


def test_synthesis_places_the_gesture_on_a_beat_and_writes_every_output(models, speech,
                                                                        tmp_path):
    wav, transcript = speech
    result = synthesize(wav, transcript=transcript, models=models)
    (g,) = result.gestures
    assert g.gesture_id == "thumbs_up" and g.trigger_word == "great" and g.word_index == 4
    assert g.snapped_to_beat and min(abs(result.beats - g.merge_time)) < 1e-9
    assert g.start == pytest.approx(g.merge_time - 0.75 * models.token_library.seconds)
    assert result.motion.num_frames == round(4.0 * result.motion.fps)
    out = tmp_path / "result"
    write_outputs(result, out, video=False, viewer=False, progress=False)
    assert sorted(p.name for p in out.iterdir()) == ["motion.bvh", "motion.glb", "speech.wav",
                                                     "timeline.json", "tokens.json"]
    timeline = json.loads((out / "timeline.json").read_text())
    assert timeline["gestures"][0]["id"] == "thumbs_up"
    assert [w["word"] for w in timeline["words"]] == WORDS and timeline["beats"]
    assert set(timeline["timings_s"]) >= {"features", "retrieval", "generation", "merge",
                                          "decode", "bvh", "glb"}
    assert load_bvh(out / "motion.bvh").num_frames == result.motion.num_frames
    glb = load_glb(out / "motion.glb")
    assert glb.num_frames == result.motion.num_frames
    np.testing.assert_allclose(glb.positions(), result.motion.positions(), atol=0.1)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".result")]


def test_same_seed_same_motion_and_the_ablations_change_it(models, speech):
    wav, transcript = speech
    a = synthesize(wav, transcript=transcript, models=models)
    b = synthesize(wav, transcript=transcript, models=models)
    np.testing.assert_array_equal(a.motion.rotations, b.motion.rotations)
    other = synthesize(wav, transcript=transcript, models=models, options=SynthOptions(seed=1))
    assert not np.allclose(a.motion.rotations, other.motion.rotations)
    plain = synthesize(wav, transcript=transcript, models=models,
                       options=SynthOptions(semantic=False))
    assert plain.gestures == [] and not np.allclose(plain.motion.rotations, a.motion.rotations)
    hard = synthesize(wav, transcript=transcript, models=models,
                      options=SynthOptions(blend=False))
    assert hard.gestures[0].merge_time == a.gestures[0].merge_time
    assert not np.allclose(hard.motion.rotations, a.motion.rotations)
    midpoint = synthesize(wav, transcript=transcript, models=models,
                          options=SynthOptions(beat_snap=False))
    g = midpoint.gestures[0]
    assert not g.snapped_to_beat and g.merge_time == pytest.approx(g.word_mid)


def test_words_past_the_audio_are_dropped_and_reported(models, speech, tmp_path):
    wav, _ = speech
    late = tmp_path / "late.json"
    late.write_text(json.dumps([{"word": "so", "start": 0.2, "end": 0.4},
                                {"word": "great", "start": 5.0, "end": 5.3}]))
    result = synthesize(wav, transcript=late, models=models)
    assert result.gestures == []
    assert "after the audio ends" in result.dropped[0].reason
    assert any("past the end of speech.wav" in w for w in result.warnings)


def test_silent_audio_warns_and_still_gives_motion(models, tmp_path):
    wav = tmp_path / "silence.wav"
    sf.write(wav, np.zeros(32000, np.float32), 16000)
    result = synthesize(wav, models=models)
    assert result.motion.num_frames == round(2.0 * result.motion.fps)
    assert any("silent" in w for w in result.warnings)
    assert any("no transcript" in w for w in result.warnings)
    with pytest.raises(SemgestError, match="silent"):  # nothing to align words to
        synthesize(wav, text="hello there", models=models)


def test_a_failed_write_leaves_the_previous_result_untouched(models, speech, tmp_path,
                                                             monkeypatch):
    wav, transcript = speech
    result = synthesize(wav, transcript=transcript, models=models)
    out = tmp_path / "result"
    write_outputs(result, out, video=False, viewer=False, progress=False)
    before = (out / "timeline.json").read_text()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("semgest.synth.outputs.save_bvh", broken)
    with pytest.raises(OSError):
        write_outputs(result, out, video=False, viewer=False, progress=False)
    assert (out / "timeline.json").read_text() == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_mismatched_or_missing_models_fail_clearly(model_dir, tmp_path):
    with pytest.raises(SemgestError, match="model folder not found"):
        load_models(tmp_path / "nothing")
    other = tmp_path / "other"
    gen = GestureGenerator.from_pretrained(model_dir / "generator")
    cfg = GeneratorConfig(**{**gen.config.to_dict(), "codebook_size": 7})
    GestureGenerator(cfg).save_pretrained(other / "generator")
    (other / "tokenizer").symlink_to(model_dir / "tokenizer")
    with pytest.raises(SemgestError, match="trained for another tokenizer"):
        load_models(other)


def test_a_tokenizer_for_another_skeleton_is_refused(model_dir, tmp_path):
    from fakes.skeleton import beat_like_skeleton, random_motion
    from semgest.motion.features import FeatureStats, motion_to_features
    from semgest.tokenizer import GestureTokenizer
    from semgest.tokenizer import get_preset as tokenizer_preset

    motion = random_motion(beat_like_skeleton(), frames=64, fps=60.0)
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    GestureTokenizer(tokenizer_preset("tiny").model, motion.skeleton, stats).save_pretrained(
        tmp_path / "other" / "tokenizer")
    (tmp_path / "other" / "generator").symlink_to(model_dir / "generator")
    with pytest.raises(SemgestError, match="tokenizer is for another skeleton"):
        load_models(tmp_path / "other")
