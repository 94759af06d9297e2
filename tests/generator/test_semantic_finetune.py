"""Semantic fine-tuning (Sec. 6.2): pairs with strokes at the merge intervals, masked loss.

A fake TTS (evenly spaced words, a silent wav) and a fake analysis (seeded features, a
beat at each word) replace piper and librosa, so the test runs in seconds; the strokes are
real: the default library's clips encoded by the tiny tokenizer.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import soundfile as sf

from semgest.audio.transcript import Word, Words
from semgest.errors import SemgestError
from semgest.generator import GestureGenerator
from semgest.generator.finetune import (
    REPORT_FILE,
    Sentence,
    SpeechCache,
    finetune_generator,
    prepare_finetune,
    resolve_tokenizer,
    rhythmic_codes,
    weights_hash,
)
from semgest.generator.train import CACHE_DIR, is_target, pair_rows, train_generator
from semgest.library import load_library
from semgest.library.tokens import TokenLibrary
from semgest.merge import place, plan_merges
from semgest.tokenizer import GestureTokenizer

WORD_S, SR = 0.3, 8000
SENTENCES = [
    Sentence("a", "so we keep growing this thing bigger and bigger every single year now",
             ((3, "growth"),)),
    Sentence("b", "you are the one who made this happen for all of us here today",
             ((0, "point_you"), (12, "point_down"))),
    Sentence("c", "there are three things I want you to take away from this talk",
             ((2, "count_three"),)),
    Sentence("d", "the station is just over there past the bridge on the left side",
             ((5, "point_there"),)),
    Sentence("e", "that was my mistake and not theirs at all so I will fix it",
             ((2, "point_me"),)),
    Sentence("f", "the office is two floors up from the lobby where we met before",
             ((5, "point_up"),)),
]
TTS_CALLS: list[str] = []


def fake_tts(text: str, wav):
    TTS_CALLS.append(text)
    tokens = text.split()
    sf.write(wav, np.zeros(int(SR * (len(tokens) * WORD_S + 0.6)), np.float32), SR)
    return Words([Word(w, 0.3 + i * WORD_S, 0.3 + (i + 0.8) * WORD_S)
                  for i, w in enumerate(tokens)])


def fake_analyse(wav, rate):
    duration = sf.info(str(wav)).duration
    steps = int(np.ceil(duration * rate))
    feats = np.random.default_rng(steps).normal(size=(steps, 48)).astype(np.float32)
    beats = 0.3 + WORD_S * np.arange(int(duration / WORD_S)) + 0.1
    return feats, beats[beats < duration], duration


@pytest.fixture(scope="module")
def base_dir(tmp_path_factory, tokenizer_dir):
    out = tmp_path_factory.mktemp("base")
    train_generator("fakepairs:unused", tokenizer_dir, out, "tiny", max_steps=20,
                    progress=False)
    return out


@pytest.fixture(scope="module")
def token_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("SEMGEST_CACHE", str(tmp_path_factory.mktemp("semgest-cache")))
    yield
    mp.undo()


def speech_cache(folder, rate):
    return SpeechCache(folder, rate, tts=fake_tts, voice="fake", analyse=fake_analyse)


@pytest.fixture(scope="module")
def setup(tmp_path_factory, base_dir, token_cache):
    out = tmp_path_factory.mktemp("ft-setup")
    rate = GestureGenerator.from_pretrained(base_dir).config.token_rate
    return prepare_finetune(base_dir, None, None, out, sentences=SENTENCES,
                            speech=speech_cache(out / "tts", rate), progress=False), out


def test_only_merge_interval_steps_are_valid_and_hold_the_stroke_codes(setup, token_cache):
    ft, out = setup
    lib = load_library()
    tokens = TokenLibrary(lib, GestureTokenizer.from_pretrained(ft.tokenizer_dir))
    speech = speech_cache(out / "tts", ft.base.config.token_rate)
    r = ft.base.config.codebooks
    assert len(ft.pairs.pairs) == len(SENTENCES)
    placed = 0
    for sentence in SENTENCES:
        pair = ft.pairs.pairs[f"sem-{sentence.id}"]
        s = speech.get(sentence.text)
        steps = pair.codes.shape[1]
        rhythm = rhythmic_codes(ft.base, s, speech.key(sentence.text), steps, ft.train.seed,
                                out / CACHE_DIR / f"rhythm-{weights_hash(ft.base)}")
        expected_valid = np.zeros(steps, bool)
        for g in pair.meta["gestures"]:
            stroke = tokens.tokens(g["id"], g["variant"])
            # the plan synthesis makes, and place()'s first step
            planned, _ = plan_merges([_P(g["word_index"], g["id"], g["label"], g["variant"])],
                                     s.words, s.beats, s.duration_s, tokens.seconds)
            seg = place(planned[0], stroke.latents, ft.base.config.token_rate,
                        len(s.features))
            a, b = seg.start_step, seg.start_step + seg.length
            assert (g["start_step"], g["end_step"]) == (a, b)
            assert a <= round(planned[0].merge_time * ft.base.config.token_rate) < b
            np.testing.assert_array_equal(pair.codes[:r, a:b], stroke.codes["body"])
            np.testing.assert_array_equal(pair.codes[r:, a:b], stroke.codes["hands"])
            expected_valid[a:b] = True
            placed += 1
        np.testing.assert_array_equal(pair.valid, expected_valid)
        # the pair ends after its last stroke and the audio look-ahead (causal: no loss after)
        last = max(g["end_step"] for g in pair.meta["gestures"])
        assert steps == min(len(s.features), last + ft.base.config.audio_lookahead)
        # outside the strokes: the base generator's own rhythmic tokens
        np.testing.assert_array_equal(pair.codes[:, ~expected_valid],
                                      rhythm[:, :len(expected_valid)][:, ~expected_valid])
        rows = pair_rows(pair, ft.base.audio_stats, ft.base.config)
        np.testing.assert_array_equal(is_target(rows[:-1, -1]), expected_valid)
    assert placed == ft.pairs.gestures == 7


class _P:
    def __init__(self, word_index, gesture_id, label, variant):
        self.word_index, self.gesture_id, self.label, self.variant = (
            word_index, gesture_id, label, variant)


def test_speech_is_synthesised_once_per_text(tmp_path):
    TTS_CALLS.clear()
    cache = speech_cache(tmp_path, 15.0)
    first = cache.get(SENTENCES[0].text)
    again = speech_cache(tmp_path, 15.0).get(SENTENCES[0].text)  # a new run: from disk
    assert [SENTENCES[0].text] == TTS_CALLS
    assert [w.word for w in again.words] == SENTENCES[0].text.split()
    np.testing.assert_array_equal(first.features, again.features)
    assert speech_cache(tmp_path, 15.0).key("x") != SpeechCache(
        tmp_path, 15.0, tts=fake_tts, voice="other", analyse=fake_analyse).key("x")


def test_finetuning_lowers_the_merge_loss_and_reports_plain_loss(tmp_path, base_dir,
                                                                 token_cache):
    base = GestureGenerator.from_pretrained(base_dir)
    speech = speech_cache(tmp_path / "tts", base.config.token_rate)
    # a high learning rate: the tiny base barely trained
    finetune_generator(base_dir, tmp_path / "ft", max_steps=40, progress=False,
                       sentences=SENTENCES, speech=speech, learning_rate=3e-3)
    report = json.loads((tmp_path / "ft" / REPORT_FILE).read_text())
    losses = report["losses"]
    assert losses["merge_train"]["after"] < 0.9 * losses["merge_train"]["before"]
    assert losses["plain_dev"]["clips"] == len(base.meta["split"]["dev"]) > 0
    assert np.isfinite([losses["plain_dev"]["before"], losses["plain_dev"]["after"]]).all()
    assert report["pairs"] == len(SENTENCES)
    drift = report["context_kl_merge_dev"]  # the rhythm around the held-out strokes
    assert drift["steps"] > 0 and 0.0 <= drift["kl"] < float("inf")
    # Free generation's timing on the same plain clips, before and after.
    timing = report["beat_align_plain_dev"]
    for when in ("before", "after"):
        assert timing[when]["beat_align_clips"]["generated"] > 0
        assert 0.0 <= timing[when]["beat_align_generated"] <= 1.0
    assert timing["before"]["beat_align_ground_truth"] == timing["after"][
        "beat_align_ground_truth"]
    tuned = GestureGenerator.from_pretrained(tmp_path / "ft")
    np.testing.assert_array_equal(tuned.audio_stats.mean, base.audio_stats.mean)  # not refit
    assert tuned.meta["finetune"]["init_from"] == str(base_dir)
    assert tuned.meta["split"] == base.meta["split"] and tuned.tokenizer_dir is not None


def test_a_foreign_tokenizer_is_refused(tmp_path, base_dir):
    import torch

    from fakes.tokenizer import synthetic_motion
    from semgest.motion.features import FeatureStats, motion_to_features
    from semgest.tokenizer import get_preset

    torch.manual_seed(1)
    motion = synthetic_motion(120, seed=3)
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    other = GestureTokenizer(get_preset("tiny").model, motion.skeleton, stats)
    other.encode(motion)
    other.save_pretrained(tmp_path / "other")
    base = GestureGenerator.from_pretrained(base_dir)
    with pytest.raises(SemgestError, match="not the one"):
        resolve_tokenizer(base_dir, base, tmp_path / "other")
    assert resolve_tokenizer(base_dir, base, None) == base.tokenizer_dir


def test_needs_a_base_generator(tmp_path):
    with pytest.raises(SemgestError, match="base generator"):
        finetune_generator(None, tmp_path)


def test_plain_mix_adds_whole_plain_windows_to_each_batch(setup, base_dir):
    from dataclasses import replace

    from semgest.generator.finetune import _base_pair_cache, plain_pairs

    ft, out = setup
    _, plain = plain_pairs(ft.base, base_dir, ft.tokenizer_dir, out / CACHE_DIR, "train")
    assert sorted(p.name for p in plain) == ft.base.meta["split"]["train"]
    # the base trained from another working folder: its one cache of these tokens is used
    found = _base_pair_cache(base_dir / CACHE_DIR, "fakepairs:/elsewhere",
                             ft.base.meta["tokenizer_hash"], None)
    assert found is not None and found.parent == base_dir / CACHE_DIR
    mixed = replace(ft, plain_mix=0.25, plain_train=plain)
    rows = [pair_rows(ft.pairs.pairs[n], ft.base.audio_stats, ft.base.config)
            for n in ft.split["train"]]
    batch = mixed.sampler(rows, 16, seed=0).batch(8, step=3)
    valid = is_target(batch[..., -1])
    assert valid[6:].all()  # 2 plain windows: every step counts
    stroke = ft.pairs.pairs["sem-a"].meta["gestures"][0]
    assert (valid[:6].sum(axis=1) >= stroke["end_step"] - stroke["start_step"]).all()


def test_context_steps_are_the_real_non_target_steps_of_semantic_windows(setup):
    from dataclasses import replace

    import torch

    from semgest.generator.train import context_mask

    ft, _ = setup
    pair = ft.pairs.pairs["sem-a"]
    rows = torch.from_numpy(pair_rows(pair, ft.base.audio_stats, ft.base.config))
    context = context_mask(rows[None])[0].numpy()
    np.testing.assert_array_equal(context[:-1], ~pair.valid)
    assert not context[-1]  # the padding row is neither target nor context
    plain = pair_rows(replace(pair, valid=None), ft.base.audio_stats, ft.base.config)
    assert not context_mask(torch.from_numpy(plain)[None]).any()


def test_keep_loss_is_zero_for_the_base_and_grows_as_the_model_drifts(setup):
    import copy

    import torch

    from semgest.generator.train import split_rows

    ft, _ = setup
    rows = [pair_rows(ft.pairs.pairs[n], ft.base.audio_stats, ft.base.config)
            for n in ft.split["train"]]
    batch = torch.from_numpy(ft.sampler(rows, 16, seed=0).batch(4, step=1))
    prev, targets, audio, _ = split_rows(batch, ft.base.config.levels)
    model = copy.deepcopy(ft.base.model).eval()
    same = ft.keep_loss(batch, model(prev, audio, targets)).detach()
    assert float(same) == pytest.approx(0, abs=1e-5)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(0.05 * torch.randn_like(p))
    logits = model(prev, audio, targets)
    drift = ft.keep_loss(batch, logits)
    assert float(drift.detach()) > 1e-3
    drift.backward()  # a training signal for the tuned model, none for the frozen base
    assert any(p.grad is not None for p in model.parameters())
    assert all(p.grad is None for p in ft.base.model.parameters())


@pytest.fixture(scope="module")
def long_window_base(tmp_path_factory, tokenizer_dir):
    """A tiny base whose 2 s training windows hold rhythm around a 1 s stroke (the tiny
    preset's 1 s windows hold nothing but the stroke)."""
    from dataclasses import replace

    from semgest.generator import config

    tiny = config.PRESETS["tiny"]
    out = tmp_path_factory.mktemp("long-base")
    mp = pytest.MonkeyPatch()
    mp.setitem(config.PRESETS, "tiny", replace(
        tiny, model=replace(tiny.model, block_size=32),
        train=replace(tiny.train, clip_seconds=2.0)))
    try:
        train_generator("fakepairs:unused", tokenizer_dir, out, "tiny", max_steps=20,
                        progress=False)
    finally:
        mp.undo()
    return out


def test_keep_weight_holds_the_base_predictions_around_the_strokes(tmp_path, long_window_base,
                                                                    token_cache):
    import torch

    from semgest.generator.train import context_mask, split_rows

    base = GestureGenerator.from_pretrained(long_window_base)
    speech = speech_cache(tmp_path / "tts", base.config.token_rate)
    drift = {}
    for keep in (0.0, 8.0):
        out = tmp_path / f"keep{keep:g}"
        finetune_generator(long_window_base, out, max_steps=30, progress=False,
                           sentences=SENTENCES, speech=speech, learning_rate=3e-3,
                           plain_mix=0.0, keep_weight=keep)
        tuned = GestureGenerator.from_pretrained(out).model.eval()
        ft = prepare_finetune(long_window_base, None, None, out, sentences=SENTENCES,
                              speech=speech, progress=False, plain_mix=0.0)
        window = base.config.block_size
        batch = torch.from_numpy(np.stack(
            [pair_rows(p, base.audio_stats, base.config)[:window]
             for p in ft.pairs.pairs.values() if p.codes.shape[1] >= window]))
        assert context_mask(batch).any()
        prev, targets, audio, _ = split_rows(batch, base.config.levels)
        with torch.no_grad():
            drift[keep] = float(ft.keep_loss(batch, tuned(prev, audio, targets)))
        assert json.loads((out / "config.json").read_text())["finetune"]["keep_weight"] == keep
    assert drift[8.0] < 0.5 * drift[0.0], drift


def test_cli_passes_the_finetune_weights(tmp_path, monkeypatch):
    from semgest import cli
    from semgest.generator import finetune

    seen = {}

    def fake(init_from, out_dir, **kw):
        seen.clear()
        seen.update(kw, init_from=init_from)
        return tmp_path

    monkeypatch.setattr(finetune, "finetune_generator", fake)
    assert cli.main(["train", "generator", "--finetune-semantic", "--init-from", "base",
                     "-o", str(tmp_path), "--keep-weight", "2.5", "--plain-mix", "0"]) == 0
    assert seen["keep_weight"] == 2.5 and seen["plain_mix"] == 0.0
    assert str(seen["init_from"]) == "base"
    assert cli.main(["train", "generator", "--finetune-semantic", "--init-from", "base",
                     "-o", str(tmp_path)]) == 0
    assert "keep_weight" not in seen and "plain_mix" not in seen  # prepare_finetune's defaults


@pytest.mark.parametrize("option", [{"keep_weight": -1.0}, {"keep_weight": float("nan")},
                                    {"plain_mix": 1.5}, {"plain_mix": -0.1}])
def test_bad_finetune_weights_are_refused_before_any_work(tmp_path, option):
    with pytest.raises(SemgestError, match=next(iter(option))):
        prepare_finetune(tmp_path / "no-base-needed", None, None, tmp_path, **option)
