"""The ``synthetic`` co-speech dataset: TTS speech paired with procedural gesture motion.

No real speech-gesture corpus can ship with semgest, so the demo generator learns from
synthetic pairs: sentences of our own annotated corpus (its *train* split only, so that
dev and test stay unseen) spoken by piper (exact word timings) in several "speakers"
(speaking rate, pitch, gesture style), each paired with rhythmic beat-gesture motion from
:mod:`semgest.data.procedural` whose strokes land on the audio's beats and stressed words.

A folder holds, per clip, ``NAME.wav``, ``NAME.words.json``, ``NAME.bvh`` (default
skeleton, 60 fps) and ``NAME.meta.json`` (written last: a clip is complete when it is
there), plus ``manifest.json`` and a ``README.md`` that says the data is synthetic.
Building resumes: complete clips are skipped, and a clip whose speech is as planned but
whose motion was made by another style, seed or version of the procedural motion keeps
its speech and is animated anew. Read it with
``open_dataset("synthetic:DIR")`` or :func:`load_synthetic`.

Silence varies per clip: the lead-in before the speech, the pauses between its sentences
and the tail after it are drawn from the clip's seed (``silence_jitter`` seconds of spread;
0 gives every clip the same). Without it the speech of every clip starts at the same
time, and a generator could place its strokes from the clip's clock alone, without
listening; with it only the audio says where the speech is.

Pitch variety is cheap: the voice is synthesised slower by the pitch ratio and then
resampled, which raises (or lowers) pitch and formants and restores the wanted rate.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import librosa
import numpy as np
import soundfile as sf
from tqdm import tqdm

from semgest.audio.beats import audio_beats
from semgest.audio.transcript import Word, Words, read_json
from semgest.audio.tts import SENTENCE_PAUSE_S, iter_speech, pick_engine
from semgest.data.dataset import open_dataset
from semgest.data.procedural import (
    PROCEDURAL_VERSION,
    SpeakerStyle,
    loudness_envelope,
    procedural_motion,
    random_style,
)
from semgest.errors import SemgestError
from semgest.io_utils import atomic_path, write_text_atomic
from semgest.motion.bvh import save_bvh
from semgest.retrieval.corpus import load_corpus

CLIP_MIN_S, CLIP_MAX_S = 4.0, 10.0
LEAD_S, TAIL_S = 0.5, 0.8  # silence around the speech: room for preparation and retraction
DEFAULT_SILENCE_JITTER_S = 1.5  # spread of the lead-in (half of it for pauses and the tail)
SECONDS_PER_WORD = 0.36  # piper's joe voice at length scale 1, for grouping sentences
DEFAULT_LENGTH_SCALES = (0.9, 1.0, 1.15)
DEFAULT_PITCHES = (0.0, 2.0, -2.0, 3.0, -3.0)  # semitones, one per speaker in turn
MANIFEST = "manifest.json"
README = "README.md"
META_SUFFIX = ".meta.json"


@dataclass(frozen=True)
class Speaker:
    name: str
    style: SpeakerStyle
    length_scale: float  # > 1 speaks slower
    pitch_semitones: float

    def to_json(self) -> dict:
        return {"name": self.name, "length_scale": self.length_scale,
                "pitch_semitones": self.pitch_semitones, "style": self.style.to_json()}


@dataclass(frozen=True)
class Silence:
    """Seconds of silence before the speech, after each sentence, and after the speech."""

    lead_s: float = LEAD_S
    pause_s: float = SENTENCE_PAUSE_S  # the pause of plain synthesis
    tail_s: float = TAIL_S

    @classmethod
    def drawn(cls, jitter_s: float, seed: int) -> Silence:
        """The defaults plus up to ``jitter_s`` (lead-in) or half of it (pauses, tail)."""
        if not 0.0 <= jitter_s <= 5.0:
            raise SemgestError(f"silence jitter must be within 0 .. 5 s, got {jitter_s}")
        if jitter_s == 0:
            return cls()
        lead, pause, tail = np.random.default_rng([seed, 5]).uniform(0.0, 1.0, 3)
        base = cls()
        return cls(round(base.lead_s + jitter_s * float(lead), 3),
                   round(base.pause_s + 0.5 * jitter_s * float(pause), 3),
                   round(base.tail_s + 0.5 * jitter_s * float(tail), 3))

    def to_json(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class ClipPlan:
    name: str
    speaker: Speaker
    sentences: tuple[str, ...]
    seed: int
    silence: Silence = Silence()


def train_sentences() -> list[str]:
    """The train split of the annotated corpus (:mod:`semgest.retrieval.corpus`)."""
    return [e.text for e in load_corpus() if e.split == "train"]


def make_speakers(count: int, length_scales=DEFAULT_LENGTH_SCALES,
                  pitches=DEFAULT_PITCHES, seed: int = 0) -> list[Speaker]:
    if count < 1:
        raise SemgestError(f"need at least one speaker, got {count}")
    if not length_scales or any(not 0.5 <= s <= 2.0 for s in length_scales):
        raise SemgestError(f"length scales must be within 0.5 .. 2, got {list(length_scales)}")
    rng = np.random.default_rng([seed, 7])
    return [Speaker(f"spk{k}", random_style(rng, f"spk{k}"),
                    float(length_scales[k % len(length_scales)]),
                    float(pitches[k % len(pitches)]))
            for k in range(count)]


def group_sentences(sentences: list[str], length_scale: float, rng: np.random.Generator
                    ) -> list[tuple[str, ...]]:
    """Consecutive sentences joined into clips of about 4-10 s of speech (estimated)."""
    groups, current, total = [], [], 0.0
    target = rng.uniform(5.0, 9.0)
    for sentence in sentences:
        seconds = len(sentence.split()) * SECONDS_PER_WORD * length_scale + 0.15
        if current and total + seconds > CLIP_MAX_S - LEAD_S - TAIL_S:
            groups.append(tuple(current))
            current, total, target = [], 0.0, rng.uniform(5.0, 9.0)
        current.append(sentence)
        total += seconds
        if total >= target:
            groups.append(tuple(current))
            current, total, target = [], 0.0, rng.uniform(5.0, 9.0)
    if current:
        groups.append(tuple(current))
    return groups


def plan_clips(sentences: list[str], speakers: list[Speaker], seed: int, share: float = 1.0,
               silence_jitter: float = 0.0) -> list[ClipPlan]:
    """Each speaker says a ``share`` of the sentences (each sentence at least one speaker),
    in order, grouped into clips differently per speaker, with silences drawn per clip
    (module doc); all fixed by the seed."""
    if not 0.0 < share <= 1.0:
        raise SemgestError(f"share must be in (0, 1], got {share}")
    n = len(speakers)
    extra = (share * n - 1.0) / (n - 1) if n > 1 else 1.0  # chance beyond one's own turn
    plans = []
    for k, speaker in enumerate(speakers):
        rng = np.random.default_rng([seed, 11, k])
        said = [s for i, s in enumerate(sentences) if i % n == k or rng.random() < extra]
        for i, group in enumerate(group_sentences(said, speaker.length_scale, rng)):
            clip_seed = _clip_seed(seed, speaker.name, i)
            plans.append(ClipPlan(f"{speaker.name}_{i:04d}", speaker, group, clip_seed,
                                  Silence.drawn(silence_jitter, clip_seed)))
    return plans


def _clip_seed(seed: int, speaker: str, index: int) -> int:
    return int(hashlib.sha256(f"{seed}/{speaker}/{index}".encode()).hexdigest()[:8], 16)


# -- speech --------------------------------------------------------------------------------------
def speak(sentences: tuple[str, ...], length_scale: float, pitch_semitones: float = 0.0,
          engine: str = "auto", silence: Silence = Silence()
          ) -> tuple[np.ndarray, int, Words]:
    """The sentences as one utterance with silence around it: audio, rate, word times.

    Each sentence is synthesised on its own, so synthesis runs on one thread.
    """
    ratio = 2.0 ** (pitch_semitones / 12.0)
    chunks, words, sr = [], [], None
    t = silence.lead_s
    for sentence in sentences:
        for piece in iter_speech(sentence, engine, length_scale * ratio):
            sr = piece.sample_rate
            if not chunks:
                chunks.append(np.zeros(round(silence.lead_s * sr * ratio), np.float32))
            words += [Word(w.word, t + w.start / ratio, t + w.end / ratio) for w in piece.words]
            pause = np.zeros(round(silence.pause_s * sr * ratio), np.float32)
            chunks += [piece.audio.astype(np.float32), pause]
            t += (len(piece.audio) + len(pause)) / (sr * ratio)
    if sr is None:
        raise SemgestError("nothing to synthesise: the sentences are empty")
    chunks.append(np.zeros(round(silence.tail_s * sr * ratio), np.float32))
    audio = np.concatenate(chunks)
    if ratio != 1.0:  # played back faster by `ratio`: higher pitch, the rate asked for
        audio = librosa.resample(audio, orig_sr=sr * ratio, target_sr=sr, res_type="soxr_hq")
    return audio, sr, Words(words)


# -- one clip --------------------------------------------------------------------------------------
def clip_paths(out_dir: Path, name: str) -> dict[str, Path]:
    return {"wav": out_dir / f"{name}.wav", "words": out_dir / f"{name}.words.json",
            "bvh": out_dir / f"{name}.bvh", "meta": out_dir / f"{name}{META_SUFFIX}"}


def clip_state(out_dir: Path, plan: ClipPlan) -> str | None:
    """"complete": all four files are there and the metadata says they were made from this
    plan (a build with other settings reuses names for other sentences); "speech": the
    speech is this plan's but the motion was made another way (another style, seed or
    procedural version); None: nothing to reuse."""
    paths = clip_paths(out_dir, plan.name)
    if not all(paths[k].is_file() for k in ("wav", "words", "meta")):
        return None
    try:
        meta = json.loads(paths["meta"].read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    wanted = _plan_meta(plan)
    if _fingerprint(meta, SPEECH_KEYS) != _fingerprint(wanted, SPEECH_KEYS):
        return None
    same_motion = _fingerprint(meta, MOTION_KEYS) == _fingerprint(wanted, MOTION_KEYS)
    return "complete" if same_motion and paths["bvh"].is_file() else "speech"


SPEECH_KEYS = ("sentences", "length_scale", "pitch_semitones", "silence")
MOTION_KEYS = ("seed", "style", "motion_version")


def _plan_meta(plan: ClipPlan) -> dict:
    return {"sentences": list(plan.sentences), "seed": plan.seed,
            "length_scale": plan.speaker.length_scale,
            "pitch_semitones": plan.speaker.pitch_semitones,
            "style": plan.speaker.style.to_json(), "silence": plan.silence.to_json(),
            "motion_version": PROCEDURAL_VERSION}


def _fingerprint(meta: dict, keys: tuple[str, ...]) -> str:
    fingerprint = {k: meta.get(k) for k in keys}
    # Clips built before silences varied had the default silence and say nothing of it;
    # those built before the procedural motion had versions were version 1.
    fingerprint["silence"] = meta.get("silence", Silence().to_json())
    fingerprint["motion_version"] = meta.get("motion_version", 1)
    return json.dumps({k: fingerprint[k] for k in keys}, sort_keys=True)


def build_clip(out_dir: Path, plan: ClipPlan, engine: str = "auto",
               reuse_speech: bool = False) -> dict:
    """Synthesise (or, with ``reuse_speech``, read back), analyse, animate and write one
    clip; returns its metadata."""
    paths = clip_paths(out_dir, plan.name)
    if reuse_speech:
        audio, sr = sf.read(paths["wav"], dtype="float32")
        words = read_json(paths["words"])
    else:
        audio, sr, words = speak(plan.sentences, plan.speaker.length_scale,
                                 plan.speaker.pitch_semitones, engine, plan.silence)
        with atomic_path(paths["wav"]) as tmp:
            sf.write(tmp, np.clip(audio, -1.0, 1.0), sr, subtype="PCM_16", format="WAV")
        words.save_json(paths["words"])
    beats = audio_beats(paths["wav"])
    seconds = len(audio) / sr
    motion, gesture_plan = procedural_motion(words, beats, loudness_envelope(audio, sr),
                                             plan.speaker.style, seconds, seed=plan.seed)
    save_bvh(motion, paths["bvh"], precision=4)
    meta = {
        "name": plan.name, "synthetic": True, "speaker": plan.speaker.name,
        "seconds": round(seconds, 4), "frames": motion.num_frames, "fps": motion.fps,
        "text": " ".join(plan.sentences), **_plan_meta(plan),
        "beats": [round(float(b), 4) for b in beats], "gestures": gesture_plan.summary(),
    }
    write_text_atomic(paths["meta"], json.dumps(meta, indent=1) + "\n")  # last: complete
    return meta


# -- the corpus ---------------------------------------------------------------------------------
def check_writable(out_dir: Path) -> None:
    """Fail early, naming the folder, if the dataset cannot be written there."""
    if out_dir.exists() and not out_dir.is_dir():
        raise SemgestError("the output exists and is not a folder", out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=out_dir)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise SemgestError(f"cannot write the dataset folder ({err.strerror or err})",
                           out_dir) from None


def build_synthetic_corpus(out_dir: str | Path, sentences: list[str] | None = None, *,
                           speakers: int = 3, length_scales=DEFAULT_LENGTH_SCALES,
                           pitches=DEFAULT_PITCHES, share: float = 1.0, seed: int = 0,
                           silence_jitter: float = DEFAULT_SILENCE_JITTER_S,
                           engine: str = "auto",
                           max_clips: int | None = None, progress: bool = True) -> dict:
    """Build (or finish building) a synthetic co-speech corpus in ``out_dir``.

    ``sentences`` default to the annotated corpus's train split. Each speaker says a
    ``share`` of them (all by default), grouped into 4-10 s clips of speech, with
    silences drawn per clip within ``silence_jitter`` seconds (module doc). Returns the manifest
    (also written to ``manifest.json``). Raises :class:`SemgestError` for no sentences,
    no speech engine, or a folder that cannot be written.
    """
    out_dir = Path(out_dir)
    sentences = train_sentences() if sentences is None else [s.strip() for s in sentences]
    sentences = [s for s in sentences if s]
    if not sentences:
        raise SemgestError("no sentences to synthesise (the sentence list is empty)")
    check_writable(out_dir)
    engine = pick_engine(engine)
    voices = make_speakers(speakers, length_scales, pitches, seed)
    plans = plan_clips(sentences, voices, seed, share, silence_jitter)[:max_clips]
    write_text_atomic(out_dir / README, readme_text(out_dir))
    started, metas = time.monotonic(), []
    bar = tqdm(plans, desc="synthetic clips", unit="clip", disable=not progress)
    for plan in bar:
        meta_path = clip_paths(out_dir, plan.name)["meta"]
        state = clip_state(out_dir, plan)
        if state == "complete":
            metas.append(json.loads(meta_path.read_text(encoding="utf-8")))
        else:
            metas.append(build_clip(out_dir, plan, engine, reuse_speech=state == "speech"))
        bar.set_postfix(speech_min=f"{sum(m['seconds'] for m in metas) / 60:.1f}")
    manifest = _manifest(metas, voices, seed, engine, time.monotonic() - started)
    manifest["share"] = share
    manifest["silence_jitter_s"] = silence_jitter
    write_text_atomic(out_dir / MANIFEST, json.dumps(manifest, indent=1) + "\n")
    return manifest


def _manifest(metas: list[dict], voices: list[Speaker], seed: int, engine: str,
              seconds_spent: float) -> dict:
    return {
        "dataset": "semgest-synthetic", "synthetic": True,
        "description": "TTS speech paired with procedurally generated beat-gesture motion; "
                       "not recorded human motion",
        "engine": engine, "seed": seed, "fps": 60,
        "clips": [{"name": m["name"], "speaker": m["speaker"], "seconds": m["seconds"],
                   "text": m["text"]} for m in metas],
        "num_clips": len(metas),
        "total_seconds": round(sum(m["seconds"] for m in metas), 2),
        "speakers": [v.to_json() for v in voices],
        "build_seconds_this_run": round(seconds_spent, 1),
    }


def readme_text(out_dir: Path) -> str:
    return f"""# Synthetic co-speech data (not recorded motion)

Every clip in this folder is **synthetic**:

* the speech (`NAME.wav`, `NAME.words.json`) is text-to-speech (piper's joe voice, or
  espeak-ng) of semgest's own annotated sentences, train split only, at several speaking
  rates and pitches;
* the motion (`NAME.bvh`, default skeleton, 60 fps) is **procedurally generated**
  rhythmic beat gestures (`semgest.data.procedural`): gesture units whose strokes land
  on the audio's beats and stressed words, sized by loudness, with breathing, weight
  shifts, head nods and hand shapes. No human was recorded.
* `NAME.meta.json` holds each clip's speaker style, speaking rate, pitch, audio beats
  and the planned strokes; `manifest.json` lists the clips.

It exists so that the demo generator can be trained without shipping a real corpus. A
model trained on it learns beat timing, not human gesture style. To train on real motion
capture, point the same command at BEAT or ZEGGS instead:

    semgest train generator --data synthetic:{out_dir} --tokenizer TOK --preset demo -o OUT
    semgest train generator --data beat:PATH/TO/beat_english_v0.2.1 --tokenizer TOK \
        --preset demo -o OUT
    semgest train generator --data zeggs:PATH/TO/zeggs --tokenizer TOK --preset demo -o OUT

(`beat2:` reads BEAT2's SMPL-X release the same way; any retargetable skeleton works.)
"""


def load_synthetic(folder: str | Path, progress: bool | None = None):
    """The clips of a synthetic corpus folder (audio, motion, words), as a Dataset."""
    return open_dataset(f"synthetic:{folder}", progress=progress)
