"""The live engine: speech arriving in chunks -> motion frames streamed as it is spoken.

A chunk is one sentence (or phrase) of speech with its exact word times, from our TTS or
from an outside one. For each chunk, in order:

* features and beats of the new audio, analysed with ``ANALYSIS_MARGIN_S`` of earlier audio
  as context; the last ``FEATURE_HOLD_S`` wait for the next chunk (their windows reach into
  audio not heard yet) unless the speech has ended;
* the generator continues across chunks with its KV cache (:meth:`GestureGenerator.stream`);
* the placements of the chunk's sentence (retrieval started as soon as its text was known)
  are planned with the words and beats so far, as in batch synthesis;
* motion is final up to the bounded lookahead before the end of the known speech
  (:func:`semgest.merge.how.lookahead_seconds`: a gesture on the next, unheard word can
  reach back that far) and ``CONTEXT_STEPS`` before the last generated token; that span is
  merged and decoded in a window with ``CONTEXT_STEPS`` of context each side (and whole
  strokes), post-processed like batch output, anchored to the last frame sent (root place
  and heading) and cross-faded over ``CROSSFADE_FRAMES`` into the frames already sent, so
  chunk boundaries do not pop.

Gestures whose influence would start in frames already sent are dropped and reported.
"""

from __future__ import annotations

import tempfile
import warnings
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import librosa
import numpy as np
import soundfile as sf

from semgest.audio.beats import audio_beats
from semgest.audio.features import audio_features
from semgest.audio.io import ANALYSIS_SR
from semgest.audio.transcript import Word, Words
from semgest.errors import SemgestError
from semgest.merge.how import (
    keep_idle_arms,
    lookahead_seconds,
    merge_latents,
    place_strokes,
    ramp_steps,
    restore_hand_shapes,
    shifted,
)
from semgest.merge.when import Dropped, PlannedGesture, plan_merges
from semgest.motion.limits import spread_forearm_twist
from semgest.motion.motion import Motion, smooth_motion
from semgest.motion.rotations import quat_mul, quat_to_matrix, yaw_quat
from semgest.retrieval.task import Placement

# Earlier audio each analysis sees: with only 2 s the features drift from a whole-file
# analysis enough to lower pose variety by a tenth against batch synthesis.
ANALYSIS_MARGIN_S = 8.0
FEATURE_HOLD_S = 0.5  # the newest audio whose features wait for the next chunk
CONTEXT_STEPS = 16  # decoder context each side of the span sent (its attention radius)
CROSSFADE_FRAMES = 40  # 2/3 s: long enough that a re-planned stroke eases in without a jerk
OPEN_END_S = 1e6  # the duration the merge planner sees while more speech may come
SEAM_FRAMES = 8  # frames each side of a boundary kept to measure what the seam adds


@dataclass
class SpeechEvent:
    """A chunk of speech, sent before the frames it goes with."""

    start_s: float
    audio: np.ndarray  # float32 mono, with the pause after it
    sample_rate: int
    words: list[Word]  # times in seconds from the start of the stream
    text: str


@dataclass
class FramesEvent:
    """Consecutive motion frames from ``start_frame`` (frame ``i`` plays at ``i / fps``)."""

    start_frame: int
    fps: float
    root: np.ndarray  # [n, 3] cm
    rotations: np.ndarray  # [n, J, 4] local quaternions xyzw

    @property
    def start_s(self) -> float:
        return self.start_frame / self.fps

    @property
    def end_s(self) -> float:
        return (self.start_frame + len(self.root)) / self.fps


@dataclass
class _Tail:
    """The frames after the last one sent, as the previous window decoded them."""

    root: np.ndarray
    rotations: np.ndarray


@dataclass
class Seam:
    """The frames around a chunk boundary as the window before it decoded them (seamless):
    ``frame`` is the first frame of the new window, ``SEAM_FRAMES`` on each side."""

    frame: int
    root: np.ndarray
    rotations: np.ndarray


@dataclass
class LiveState:
    words: list[Word] = field(default_factory=list)
    beats: list[float] = field(default_factory=list)
    placements: list[Any] = field(default_factory=list)
    gestures: list[PlannedGesture] = field(default_factory=list)
    dropped: list[Dropped] = field(default_factory=list)


class LiveSession:
    """Motion for speech that arrives chunk by chunk; see the module doc.

    ``add(audio, sample_rate, words, placements)`` takes one chunk (``words`` relative to
    the chunk, ``placements`` with word indices within it) and returns the events it makes;
    ``finish()`` returns the rest. ``pause_s`` of silence follows each chunk (our TTS's
    pause between sentences; 0 for an outside TTS that sends its own).
    """

    def __init__(self, models, options, *, pause_s: float = 0.0,
                 record_seams: bool = False) -> None:
        self.models, self.options, self.pause_s = models, options, pause_s
        gen, tok = models.generator, models.tokenizer
        self.rate, self.fps = gen.config.token_rate, tok.config.fps
        self.down = tok.config.downsample
        self.stream = gen.stream(top_k=options.top_k, temperature=options.temperature,
                                 seed=options.seed)
        self.stroke_s = models.token_library.seconds
        self.lookahead_s = lookahead_seconds(self.stroke_s, options.ramp_seconds,
                                             options.search_seconds)
        self.ramp = ramp_steps(self.rate, options.ramp_seconds)
        self.state = LiveState()
        self.audio16 = np.zeros(0, np.float32)  # all speech so far at the analysis rate
        self.end_s = 0.0  # end of the speech received
        self.rows = 0  # feature rows pushed to the generator
        self.latents: dict[str, list[np.ndarray]] = {"body": [], "hands": []}
        self.steps = 0  # tokens generated
        self.sent = 0  # steps whose frames were sent
        self.tail: _Tail | None = None
        self._last_sent: _Tail | None = None  # the last SEAM_FRAMES frames sent
        self.seams: list[Seam] | None = [] if record_seams else None
        self._known: set[tuple[str, int]] = set()  # gestures planned when frames were sent
        self._strokes: dict[tuple[str, int], dict[str, np.ndarray]] = {}
        self._folder = tempfile.TemporaryDirectory(prefix="semgest-live-")
        self.finished = False

    # -- input -----------------------------------------------------------------------------
    def add(self, audio: np.ndarray, sample_rate: int, words: list[Word],
            placements: list | Future | None = None, text: str | None = None) -> list:
        """``placements`` may be a future (retrieval still running): the audio is analysed
        and its tokens generated before it is waited for."""
        if self.finished:
            raise SemgestError("the live session has finished; start a new one")
        audio = np.asarray(audio, dtype=np.float32).reshape(-1)
        if sample_rate <= 0 or not len(audio) or not np.isfinite(audio).all():
            raise SemgestError("a speech chunk needs finite samples and a positive rate")
        start = self.end_s
        audio = np.concatenate([audio, np.zeros(round(self.pause_s * sample_rate), np.float32)])
        first_word = len(self.state.words)
        timed = [Word(w.word, start + w.start, start + w.end) for w in words]
        self.state.words.extend(timed)
        self._append_audio(audio, sample_rate)
        self.end_s = start + len(audio) / sample_rate
        event = SpeechEvent(start, audio, sample_rate, timed,
                            text or " ".join(w.word for w in words))
        self._analyse(start, final=False)
        if isinstance(placements, Future):
            placements = placements.result()
        self.state.placements.extend(
            Placement(first_word + p.word_index, p.word, p.gesture_id, p.label)
            for p in placements or [])
        return [event, *self._send(final=False)]

    def finish(self) -> list:
        """The frames of the rest of the speech."""
        if self.finished:
            return []
        self.finished = True
        if self.end_s <= 0:
            return []
        self._analyse(self.end_s, final=True)
        events = self._send(final=True)
        self._folder.cleanup()
        return events

    # -- analysis and generation -----------------------------------------------------------
    def _append_audio(self, audio: np.ndarray, sample_rate: int) -> None:
        if sample_rate != ANALYSIS_SR:
            audio = librosa.resample(audio, orig_sr=sample_rate, target_sr=ANALYSIS_SR,
                                     res_type="soxr_hq")
        self.audio16 = np.concatenate([self.audio16, audio.astype(np.float32)])

    def _analyse(self, new_from_s: float, final: bool) -> None:
        """Features of the steps the audio now allows, pushed to the generator; the beats
        of the audio after ``new_from_s``."""
        total = len(self.audio16) / ANALYSIS_SR
        last = int(np.ceil(total * self.rate - 1e-9)) if final else \
            int(np.floor(max(0.0, total - FEATURE_HOLD_S) * self.rate))
        first_s = max(0.0, min(self.rows, last) / self.rate - ANALYSIS_MARGIN_S)
        first_step = int(np.floor(first_s * self.rate))
        a = round(first_step / self.rate * ANALYSIS_SR)
        wav = Path(self._folder.name) / "window.wav"
        sf.write(wav, self.audio16[a:], ANALYSIS_SR, subtype="FLOAT")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if last > self.rows:
                feats = audio_features(wav, self.rate)
                rows = feats[self.rows - first_step:last - first_step]
                if len(rows) < last - self.rows:  # the window ends a row short
                    pad = np.repeat(feats[-1:], last - self.rows - len(rows), axis=0)
                    rows = np.concatenate([rows, pad])
                self.rows = last
                self._add_tokens(self.stream.push(rows))
            beats = audio_beats(wav) + first_step / self.rate
        later = self.state.beats[-1] if self.state.beats else -1.0
        self.state.beats.extend(float(b) for b in beats if b >= max(new_from_s, later + 1e-6))
        if final:
            self._add_tokens(self.stream.finish())

    def _add_tokens(self, tokens) -> None:
        if not len(tokens):
            return
        for part, z in self.models.tokenizer.latents(tokens).items():
            self.latents[part].append(z)
        self.steps += len(tokens)

    # -- merge, decode, send ---------------------------------------------------------------
    def _plan(self, final: bool):
        duration = self.end_s if final else OPEN_END_S
        planned, dropped = plan_merges(
            self.state.placements, Words(self.state.words), np.asarray(self.state.beats),
            duration, self.stroke_s, beat_snap=self.options.beat_snap,
            search_s=self.options.search_seconds, hands_of=self.models.library.hands)
        segments, kept = place_strokes(planned, self._stroke, self.rate,
                                       self.steps if final else 1 << 30, dropped)
        return segments, kept, dropped

    def _stroke(self, g: PlannedGesture):
        """The gesture's stroke latents, read once per session (raises SemgestError)."""
        key = (g.gesture_id, g.variant)
        if key not in self._strokes:
            self._strokes[key] = self.models.token_library.tokens(*key).latents
        return self._strokes[key]

    def _reach(self, seg) -> tuple[int, int]:
        """Steps a segment changes: its ramps and the arms' ease around it."""
        ease = max(self.ramp, int(np.ceil(0.6 * self.rate)))
        return seg.start_step - ease, seg.start_step + seg.length + ease

    def _send(self, final: bool) -> list:
        if final:
            stop = self.steps
        else:
            stop = min(int(np.floor((self.end_s - self.lookahead_s) * self.rate)),
                       self.steps - CONTEXT_STEPS)
        if stop <= self.sent:
            return []
        segments, _, dropped = self._plan(final)
        usable = []
        for seg in segments:
            key = (seg.gesture.gesture_id, seg.gesture.word_index)
            if key not in self._known and max(self._reach(seg)[0], 0) < self.sent:
                dropped.append(Dropped(*key, "retrieved after its motion was streamed"))
                continue
            usable.append(seg)
        self._known |= {(s.gesture.gesture_id, s.gesture.word_index) for s in usable}
        self.state.gestures = [s.gesture for s in usable]
        self.state.dropped = dropped
        return [self._frames(self.sent, stop, usable, final)]

    def _frames(self, a: int, b: int, segments, final: bool) -> FramesEvent:
        lo = max(0, a - CONTEXT_STEPS)
        hi = self.steps if final else min(self.steps, b + CONTEXT_STEPS)
        near = [s for s in segments if self._reach(s)[1] > lo and self._reach(s)[0] < hi]
        lo = max(0, min([lo] + [s.start_step - self.ramp for s in near]))
        raw = {p: np.concatenate(z)[lo:hi] for p, z in self.latents.items()}
        window = shifted(near, lo)
        merged, weight = merge_latents(raw, window, ramp=self.ramp, blend=self.options.blend)
        motion = self._decode(merged, raw, window, weight)
        first, count = (a - lo) * self.down, (b - a) * self.down
        if final:
            count = min(count, max(0, round(self.end_s * self.fps) - a * self.down))
        root = motion.root_translation[first:]
        rotations = motion.rotations[first:]
        root, rotations = self._anchored(root, rotations)
        self._record_seam(a * self.down)
        root, rotations = self._crossfaded(root, rotations)
        self.tail = _Tail(root[count:], rotations[count:])
        root, rotations = root[:count], rotations[:count]
        if count:
            self._last_sent = _Tail(root[-SEAM_FRAMES:], rotations[-SEAM_FRAMES:])
        self.sent = b
        return FramesEvent(a * self.down, self.fps, root, rotations)

    def _record_seam(self, frame: int) -> None:
        """With ``record_seams``, the previous window's own frames around this boundary."""
        if self.seams is None or self.tail is None or self._last_sent is None:
            return
        after = min(SEAM_FRAMES, len(self.tail.root))
        self.seams.append(Seam(
            frame, np.concatenate([self._last_sent.root, self.tail.root[:after]]),
            np.concatenate([self._last_sent.rotations, self.tail.rotations[:after]])))

    def _decode(self, merged, raw, segments, weight) -> Motion:
        tok, opts = self.models.tokenizer, self.options
        motion = tok.decode_latents(merged)
        if any(s.gesture.hands in ("left", "right") for s in segments):
            motion = keep_idle_arms(motion, tok.decode_latents(raw), segments, weight,
                                    self.down)
        if opts.hand_shapes or opts.library_arms:
            shapes = [self.models.token_library.stroke_motion(s.gesture.gesture_id,
                                                              s.gesture.variant)
                      for s in segments]
            motion = restore_hand_shapes(motion, segments, shapes, weight, self.down,
                                         arms=opts.library_arms, fingers=opts.hand_shapes)
        return spread_forearm_twist(smooth_motion(motion, opts.smooth_seconds))

    def _anchored(self, root: np.ndarray, rotations: np.ndarray):
        """The window turned and moved so that its first frame to send stands where the
        previous window put that frame (the decoder integrates the root from the window's
        start, so each window has its own origin)."""
        if self.tail is None or not len(self.tail.root):
            return root, rotations
        want_xz, want_yaw = self.tail.root[0, [0, 2]], _heading(self.tail.rotations[:1, 0])[0]
        turn = want_yaw - _heading(rotations[:1, 0])[0]
        c, s = np.cos(turn), np.sin(turn)
        xz = root[:, [0, 2]] - root[0, [0, 2]]
        root = root.copy()
        root[:, 0] = want_xz[0] + c * xz[:, 0] + s * xz[:, 1]
        root[:, 2] = want_xz[1] - s * xz[:, 0] + c * xz[:, 1]
        rotations = rotations.copy()
        rotations[:, 0] = quat_mul(yaw_quat(np.full(len(rotations), turn)), rotations[:, 0])
        return root, rotations

    def _crossfaded(self, root: np.ndarray, rotations: np.ndarray):
        """The first frames eased from the previous window's decode into this one."""
        if self.tail is None:
            return root, rotations
        n = min(CROSSFADE_FRAMES, len(self.tail.root), len(root))
        if n == 0:
            return root, rotations
        w = _smootherstep(np.arange(1, n + 1) / (n + 1))[:, None]
        root, rotations = root.copy(), rotations.copy()
        root[:n] = (1 - w) * self.tail.root[:n] + w * root[:n]
        q0, q1 = self.tail.rotations[:n], rotations[:n]
        sign = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0, -1.0, 1.0)
        q = (1 - w[..., None]) * q0 + w[..., None] * sign * q1
        rotations[:n] = q / np.linalg.norm(q, axis=-1, keepdims=True)
        return root, rotations


def warm_up_live() -> None:
    """The first feature and beat analysis costs seconds (librosa's lazy set-up): pay it
    while loading."""
    noise = 0.05 * np.random.default_rng(0).standard_normal(ANALYSIS_SR).astype(np.float32)
    with tempfile.TemporaryDirectory(prefix="semgest-live-") as folder:
        wav = Path(folder) / "warm.wav"
        sf.write(wav, noise, ANALYSIS_SR, subtype="FLOAT")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            audio_features(wav)
            audio_beats(wav)


def _smootherstep(x: np.ndarray) -> np.ndarray:
    """0 -> 1 with zero slope and curvature at both ends: the eased difference adds no jerk
    spike where the fade begins or ends (a half cosine's curvature jumps there)."""
    return x * x * x * (x * (6 * x - 15) + 10)


def _heading(root_rot: np.ndarray) -> np.ndarray:
    """Yaw of the root's forward (+Z) axis on the floor, radians."""
    mat = quat_to_matrix(root_rot)
    return np.arctan2(mat[:, 0, 2], mat[:, 2, 2])
