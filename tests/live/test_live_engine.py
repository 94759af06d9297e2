"""Live synthesis with tiny models: incremental generation equals batch generation, frames
come in order with continuous timestamps, chunk boundaries do not jerk, outputs parse."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from fakes.live import speech_chunk
from semgest.generator import GestureGenerator, get_preset
from semgest.live import FramesEvent, LiveSession, SpeechChunk, SpeechEvent, sentences_of
from semgest.live.bench import boundary_jerk, lead_seconds, streamed_motion
from semgest.live.output import bvh_header, bvh_lines, jsonl_lines, ws_messages
from semgest.live.runner import speech_events
from semgest.synth.options import SynthOptions


@pytest.fixture(scope="module")
def sharp_generator() -> GestureGenerator:
    torch.manual_seed(0)
    gen = GestureGenerator(get_preset("tiny").model)
    with torch.no_grad():  # sharper than the near-uniform init, so codes depend on context
        for p in gen.model.parameters():
            p.mul_(20.0 if p.dim() >= 2 else 1.0)
    return gen


@pytest.mark.parametrize("cuts", [[70], [1, 2, 3, 64], [5, 30, 35]])
def test_incremental_generation_equals_batch(sharp_generator, cuts):
    feats = np.random.default_rng(1).normal(size=(sum(cuts), 48)).astype(np.float32)
    batch = sharp_generator.generate(feats, seed=7)
    stream = sharp_generator.stream(seed=7)
    pieces, at = [], 0
    for n in cuts:  # windows slide (block 16) inside and across pushes
        pieces.append(stream.push(feats[at:at + n]))
        at += n
    pieces.append(stream.finish())
    body = np.concatenate([p.body for p in pieces], axis=1)
    hands = np.concatenate([p.hands for p in pieces], axis=1)
    np.testing.assert_array_equal(body, batch.body)
    np.testing.assert_array_equal(hands, batch.hands)
    other = sharp_generator.generate(feats, seed=8)
    assert not np.array_equal(other.body, batch.body)  # the seed matters: the test can fail


def run_session(models, seconds=(2.5, 3.0, 2.0)):
    chunks = []
    for i, s in enumerate(seconds):
        audio, words = speech_chunk(s, i)
        chunks.append(SpeechChunk(audio, 16000, words))
    return list(speech_events(models, chunks, SynthOptions(seed=0)))


@pytest.fixture(scope="module")
def events(models):
    return run_session(models)


def test_frames_arrive_in_order_and_cover_the_speech(events, models):
    speech = [e for e in events if isinstance(e, SpeechEvent)]
    frames = [e for e in events if isinstance(e, FramesEvent)]
    assert isinstance(events[-1], LiveSession)
    assert len(speech) == 3 and len(frames) >= 3
    expected = 0
    for f in frames:
        assert f.start_frame == expected  # no gap, no overlap
        assert f.rotations.shape[1:] == (len(models.tokenizer.skeleton), 4)
        np.testing.assert_allclose(np.linalg.norm(f.rotations, axis=-1), 1.0, atol=1e-5)
        expected += len(f.root)
    assert expected == round(7.5 * 60)
    # speech of a chunk is sent before the frames that play it
    sent_audio = 0.0
    for e in events[:-1]:
        if isinstance(e, SpeechEvent):
            sent_audio = e.start_s + len(e.audio) / e.sample_rate
        else:
            assert e.end_s <= sent_audio + 1e-6
    assert events[-1].state.gestures  # "great" in every chunk: thumbs_up was placed


def test_no_jump_at_chunk_boundaries(events, models):
    frames = [e for e in events if isinstance(e, FramesEvent)]
    motion = streamed_motion(models, frames)
    seams = boundary_jerk(motion, frames)
    assert seams["boundaries"] >= 2
    assert seams["boundary_jerk_ratio"] <= 1.5, seams
    root_steps = np.linalg.norm(np.diff(motion.root_translation, axis=0), axis=1)
    assert root_steps.max() < 5.0  # cm per frame: the root never jumps


def test_lead_is_measured_against_playback():
    fps = 60.0
    frames = [FramesEvent(0, fps, np.zeros((120, 3)), np.zeros((120, 1, 4))),
              FramesEvent(120, fps, np.zeros((60, 3)), np.zeros((60, 1, 4)))]
    assert lead_seconds(frames, [1.0, 2.5]) == pytest.approx(0.5)  # 2 s out, 1.5 s played
    assert lead_seconds(frames, [1.0, 3.5]) == pytest.approx(-0.5)  # playback starved


def test_sentences_wait_for_their_end():
    lines = ["Hello there. This is", "a test, and more", "words! Last bit"]
    assert list(sentences_of(lines)) == ["Hello there.", "This is a test, and more words!",
                                         "Last bit"]


def test_outputs_parse(events, models):
    skeleton, fps = models.tokenizer.skeleton, models.tokenizer.config.fps
    speech = next(e for e in events if isinstance(e, SpeechEvent))
    frames = next(e for e in events if isinstance(e, FramesEvent))
    line = json.loads(jsonl_lines(speech)[0])
    assert line["type"] == "speech" and line["words"][0]["word"] == "so"
    rows = [json.loads(x) for x in jsonl_lines(frames)]
    assert len(rows) == len(frames.root)
    assert rows[1]["t"] == pytest.approx(1 / fps, abs=1e-5)
    assert len(rows[0]["rotations"]) == len(skeleton)
    head = bvh_header(skeleton, fps)
    assert head.startswith("HIERARCHY") and head.splitlines()[-1].startswith("Frame Time")
    values = bvh_lines(frames, skeleton)
    assert len(values) == len(frames.root)
    assert len(values[0].split()) == skeleton.num_channels
    messages = list(ws_messages(events, skeleton, fps))
    assert messages[0]["type"] == "header" and messages[-1]["type"] == "end"
    first = next(m for m in messages if m["type"] == "frames")
    assert len(first["rotations"]) == first["count"] * len(skeleton) * 4
