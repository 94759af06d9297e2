"""The packaged models keep library gestures as authored once merged into rhythmic motion:
two-handed gestures stay two-handed, one-handed ones leave the other arm its rhythm."""

from __future__ import annotations

import pytest

from semgest.synth.models import PACKAGE_MODELS, SAMPLE_SPEECH, load_models

pytestmark = pytest.mark.skipif(not (PACKAGE_MODELS / "generator").is_dir(),
                                reason="the demo models are not packaged in this checkout")

MAX_WRIST_ERROR_CM = 8.0
MAX_IDLE_DRIFT_CM = 3.0


@pytest.fixture(scope="module")
def models():
    return load_models()


@pytest.fixture(scope="module")
def fidelity(models):
    from semgest.audio.features import audio_features
    from semgest.eval.gesture_fidelity import gesture_fidelity

    tokens = models.generator.generate(
        audio_features(SAMPLE_SPEECH, models.generator.config.token_rate), seed=0)
    return gesture_fidelity(models, tokens, list(models.library.ids))


def test_two_handed_gestures_keep_both_hands_where_the_library_has_them(fidelity):
    both = [f for f in fidelity if f.hands == "both"]
    assert both, "the default library has two-handed gestures"
    off = {f.gesture_id: {s: round(e, 1) for s, e in f.wrist_error_cm.items()}
           for f in both if max(f.wrist_error_cm.values()) > MAX_WRIST_ERROR_CM}
    assert not off, f"wrists further than {MAX_WRIST_ERROR_CM} cm from the library's: {off}"


def test_one_handed_gestures_leave_the_other_arm_its_rhythm(fidelity):
    one = [f for f in fidelity if f.hands != "both"]
    assert one
    drift = {f.gesture_id: round(f.idle_error_cm, 1) for f in one
             if f.idle_error_cm > MAX_IDLE_DRIFT_CM}
    assert not drift, f"idle wrists moved off the rhythmic motion: {drift}"


BEAT2_CLIPS = ("2_scott_0_1_1", "2_scott_0_2_2", "2_scott_0_3_3")


@pytest.mark.parametrize("speech", ["sample", *BEAT2_CLIPS])
def test_synthesised_motion_keeps_joint_limits(speech, models, request):
    """Wrist twist <= 70 deg, no elbow bent backwards, no wrist inside the torso: on the
    demo's speech and on real speech (BEAT2, when ../shared/data is there)."""
    from semgest.motion.limits import MAX_WRIST_TWIST_DEG, TORSO_CLEARANCE_CM, limit_report
    from semgest.synth.options import SynthOptions
    from semgest.synth.run import synthesize

    if speech == "sample":
        audio, transcript = SAMPLE_SPEECH, SAMPLE_SPEECH.with_suffix(".words.json")
    else:
        transcript = request.getfixturevalue("beat2_dir") / f"{speech}.TextGrid"
        audio = transcript.with_suffix(".wav")
    result = synthesize(audio, transcript=transcript, models=models,
                        options=SynthOptions(retriever="embedding"))
    report = limit_report(result.motion)
    assert report["wrist_twist_max_deg"] <= MAX_WRIST_TWIST_DEG + 1e-6
    assert report["elbow_backwards_deg"] < 1.0
    assert report["wrist_torso_clearance_cm"] > TORSO_CLEARANCE_CM
