"""``semgest eval synth``: the structure of the paper's Table 2 on a test set.

Rows: ground truth (where the data has motion), ours, ours without semantic alignment,
ours with the naive (numbered) indexer. The naive row needs its own retriever adapter,
trained with ``semgest train retriever --scheme naive`` (``naive_adapter``): a fine-tuned
adapter carries the identifier scheme it was trained with, so the model folder's adapter
would only repeat "ours". Without one the row is left out, with a note saying so.

Columns: FGD (lower is better), SC, BeatAlign, L1 diversity (and, in the JSON, jerk /
acceleration), each the mean and standard deviation over ``runs`` syntheses with seeds
``seed .. seed + runs - 1`` (the paper: 10 runs).

Test items come from a data spec:

* ``READER:FOLDER`` -- any dataset with speech audio (``beat2``, ``beat``, ``zeggs``,
  ``synthetic``, ``folder``): its audio, its words (TextGrid / JSON) and its motion as
  ground truth (retargeted to the default skeleton);
* ``corpus[:SPLIT]`` -- sentences of the annotated corpus (default the test split), spoken
  by our TTS in groups of ``sentences_per_item``; no ground-truth motion.

FGD and SC are computed on sentence-level segments (:func:`semgest.audio.transcript.
split_sentences` of the timed words), BeatAlign on each item's whole motion against its
audio beats, L1 diversity over all segments of a run. FGD's real side is the ground truth's
segments, or, for data without motion, the clips of ``reference`` (a source spec of
:mod:`semgest.eval.data`, e.g. ``library``); FGD is ``null`` when there is neither.

FGD and SC use the encoders packaged in ``semgest/eval/data/{fgd,sc}`` (trained on our own
data only: the default library, the synthetic corpus, the annotated sentences) unless
others are given; the results and the report name the encoders and their training data.

The synthesis function is injectable (``synthesize=``), so that the evaluation runs with any
callable of :func:`semgest.synth.run.synthesize`'s signature.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from semgest.audio.beats import audio_beats
from semgest.audio.transcript import Words, read_json, read_transcript, split_sentences
from semgest.audio.tts import synthesize as tts
from semgest.audio.tts import words_json_path
from semgest.data import open_dataset
from semgest.errors import SemgestError
from semgest.eval.data import iter_clips, on_default_skeleton
from semgest.eval.fgd import FGDEncoder, frechet_distance
from semgest.eval.metrics import beat_align, kinematic_stats, l1_diversity
from semgest.eval.motion_stats import motion_statistics
from semgest.eval.report import SYSTEM_LABELS as SYSTEM_LABELS
from semgest.eval.report import write_report
from semgest.eval.semantic import SemanticScorer, semantic_scores
from semgest.io_utils import write_text_atomic
from semgest.motion.motion import Motion
from semgest.retrieval.corpus import SPLITS, load_corpus
from semgest.retrieval.finetune import read_adapter_state
from semgest.synth.models import load_models
from semgest.synth.options import SynthOptions
from semgest.synth.run import synthesize as synthesize_one

MIN_SEGMENT_S = 0.5
MAX_SENTENCE_WORDS = 20  # transcripts without punctuation (TextGrids) split at pauses or here
SYSTEMS: dict[str, dict[str, Any]] = {
    "ours": {"semantic": True, "id_scheme": "semantic"},
    "ours_no_semantic": {"semantic": False, "id_scheme": "semantic"},
    "ours_naive_indexer": {"semantic": True, "id_scheme": "naive"},
}
NAIVE_SYSTEM = "ours_naive_indexer"
METRICS = ("fgd", "sc", "beat_align", "l1_diversity")
EXTRA_METRICS = ("acceleration_mean", "jerk_mean", "gestures_per_item")


@dataclass
class EvalItem:
    """One test recording: speech, timed words, and ground-truth motion when known."""

    name: str
    audio: Path
    words: Words
    motion: Motion | None = None
    beats: np.ndarray | None = None  # audio beats (seconds), computed once
    meta: dict[str, Any] = field(default_factory=dict)

    def audio_beat_times(self) -> np.ndarray:
        if self.beats is None:
            self.beats = audio_beats(self.audio)
        return self.beats

    def sentence_spans(self) -> list[tuple[float, float, str]]:
        """(start s, end s, text) of each sentence long enough to score."""
        spans = []
        if self.words.has_times:
            for s in split_sentences(self.words, max_words=MAX_SENTENCE_WORDS):
                start, end = s.words[0].start, s.words[-1].end
                if end - start >= MIN_SEGMENT_S:
                    spans.append((float(start), float(end), s.text))
        if not spans and len(self.words):
            start = self.words[0].start or 0.0
            end = self.words[-1].end if self.words[-1].end is not None else None
            spans.append((float(start), float(end) if end else float("inf"), self.words.text))
        return spans


def cut_segments(motion: Motion, spans: Sequence[tuple[float, float, str]]
                 ) -> list[tuple[Motion, str]]:
    out = []
    for start, end, text in spans:
        a = max(0, round(start * motion.fps))
        b = min(motion.num_frames, round(min(end, motion.seconds) * motion.fps))
        if b - a >= max(2, round(MIN_SEGMENT_S * motion.fps)):
            out.append((motion.slice(a, b), text))
    return out


# -- test items ---------------------------------------------------------------------------
def load_test_items(data: str, *, max_items: int | None = None, work_dir: str | Path | None = None,
                    sentences_per_item: int = 4) -> list[EvalItem]:
    """Test items of ``data`` (see the module doc)."""
    reader, _, rest = data.partition(":")
    if reader == "corpus":
        return corpus_items(rest or "test", max_items, work_dir, sentences_per_item)

    dataset = open_dataset(data)
    sources = [s for s in dataset.sources if s.audio is not None][:max_items]
    if not sources:
        raise SemgestError(f"no clip of {data!r} has speech audio beside its motion")
    items = []
    for source in sources:
        clip = dataset.load(source)
        words = clip.words if clip.words is not None else (
            read_transcript(source.words) if source.words else Words())
        items.append(EvalItem(clip.name or source.motion.stem, Path(source.audio), words,
                              on_default_skeleton(clip.motion), meta=dict(clip.meta)))
    return items


def corpus_items(split: str, max_items: int | None, work_dir: str | Path | None,
                 sentences_per_item: int) -> list[EvalItem]:
    """Corpus sentences of ``split`` spoken by the TTS (cached in ``work_dir/tts``)."""
    if split not in SPLITS:
        raise SemgestError(f"corpus split {split!r} is none of {SPLITS}")
    sentences = [e.text for e in load_corpus() if e.split == split]
    groups = [sentences[i:i + sentences_per_item]
              for i in range(0, len(sentences), sentences_per_item)][:max_items]
    folder = Path(work_dir or Path.cwd() / "eval-synth") / "tts"
    folder.mkdir(parents=True, exist_ok=True)
    items = []
    for k, group in enumerate(groups):
        text = " ".join(group)
        key = hashlib.sha256(text.encode()).hexdigest()[:12]
        wav = folder / f"{split}-{k:03d}-{key}.wav"
        words_path = words_json_path(wav)
        if wav.is_file() and words_path.is_file():
            words = read_json(words_path)
        else:
            words = tts(text, wav)
            words.save_json(words_path)
        items.append(EvalItem(f"{split}-{k:03d}", wav, words, None, meta={"text": text}))
    return items


# -- systems ------------------------------------------------------------------------------
def naive_adapter_scheme(adapter: str | Path) -> str:
    """The identifier scheme a retriever adapter folder was trained with."""
    return str(read_adapter_state(adapter).get("config", {}).get("scheme", "semantic"))


def plan_systems(systems: Sequence[str], naive_adapter: str | Path | None
                 ) -> tuple[list[str], dict[str, str]]:
    """The systems to run and ``{system: why it is left out}``.

    The naive row runs only with a naive-scheme adapter: with the model folder's adapter it
    would silently copy "ours" (the adapter, not ``id_scheme``, decides the identifiers)."""
    unknown = [s for s in systems if s not in SYSTEMS]
    if unknown:
        raise SemgestError(f"unknown systems {unknown}; known: {', '.join(SYSTEMS)}")
    if NAIVE_SYSTEM not in systems:
        return list(systems), {}
    if naive_adapter is None:
        why = ("no naive-scheme retriever adapter was given (--naive-adapter DIR, "
               "from `semgest train retriever --scheme naive`); the fine-tuned adapter "
               "brings its own identifier scheme, so this row would only repeat Ours")
        return [s for s in systems if s != NAIVE_SYSTEM], {NAIVE_SYSTEM: why}
    scheme = naive_adapter_scheme(naive_adapter)
    if scheme != "naive":
        raise SemgestError(f"the naive-indexer adapter was trained with the {scheme!r} "
                           "scheme, not 'naive'", naive_adapter)
    return list(systems), {}


def system_options(system: str, naive_adapter: str | Path | None) -> dict[str, Any]:
    """The pipeline options that make ``system`` (before the user's overrides)."""
    options = dict(SYSTEMS[system])
    if system == NAIVE_SYSTEM:
        options["retriever_adapter"] = str(naive_adapter)
    return options


# -- scoring ------------------------------------------------------------------------------
PACKAGED_ENCODERS = Path(__file__).resolve().parent / "data"
THIRD_PARTY_READERS = ("seg", "beat", "beat2", "zeggs", "smplx")


def packaged_encoder(kind: str) -> Path | None:
    """The packaged own-data encoder folder for ``kind`` (``fgd`` / ``sc``), if shipped."""
    folder = PACKAGED_ENCODERS / kind
    return folder if (folder / "config.json").is_file() else None


def describe_encoder(path: str | Path | None) -> dict[str, Any] | None:
    """Where an encoder is and what it was trained on (from its ``config.json``)."""
    if path is None:
        return None
    folder = Path(path).resolve()
    try:
        meta = json.loads((folder / "config.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        meta = {}
    data = str(meta.get("data", "unknown"))
    readers = {part.strip().partition(":")[0] for part in data.split(",")}
    return {"path": str(path), "packaged": folder.parent == PACKAGED_ENCODERS,
            "data": data, "step": meta.get("step"),
            "third_party_data": bool(readers & set(THIRD_PARTY_READERS))}


@dataclass
class Scorers:
    fgd_encoder: Any | None = None  # FGDEncoder
    sc_encoder: Any | None = None  # SemanticScorer
    reference_segments: list[Motion] | None = None  # FGD's real side when there is no GT


def load_scorers(fgd_encoder: str | Path | None, sc_encoder: str | Path | None,
                 reference: str | None = None) -> Scorers:
    fgd_model = FGDEncoder.from_pretrained(fgd_encoder) if fgd_encoder else None
    sc_model = SemanticScorer.from_pretrained(sc_encoder) if sc_encoder else None
    ref = [c.motion for c in iter_clips(reference)] if reference else None
    return Scorers(fgd_model, sc_model, ref)


def score_motions(items: Sequence[EvalItem], motions: Sequence[Motion], scorers: Scorers,
                  real_segments: list[Motion] | None, sigma: float = 0.3,
                  gestures: Sequence[int] | None = None) -> dict[str, Any]:
    """The metrics of one system's motions (one per item) in one run."""
    segments, texts = [], []
    for item, motion in zip(items, motions, strict=True):
        for seg, text in cut_segments(motion, item.sentence_spans()):
            segments.append(seg)
            texts.append(text)
    per_item_beat = [beat_align(m, it.audio_beat_times(), sigma)
                     for it, m in zip(items, motions, strict=True)]
    beat = [b for b in per_item_beat if np.isfinite(b)]
    kin = [kinematic_stats(m) for m in motions]
    out: dict[str, Any] = {
        "segments": len(segments),
        "beat_align": float(np.mean(beat)) if beat else None,
        "l1_diversity": _finite(l1_diversity(segments)),
        "acceleration_mean": float(np.mean([k["acceleration_mean"] for k in kin])),
        "jerk_mean": float(np.mean([k["jerk_mean"] for k in kin])),
        "fgd": None, "sc": None,
    }
    if gestures is not None:
        out["gestures_per_item"] = float(np.mean(gestures))
    out["motion_statistics"] = mean_motion_statistics(motions, per_item_beat)
    if scorers.fgd_encoder is not None and real_segments and len(segments) >= 2:
        real = scorers.fgd_encoder.embed(real_segments)
        gen = scorers.fgd_encoder.embed(segments)
        out["fgd"] = frechet_distance(real, gen)
    if scorers.sc_encoder is not None and segments:
        out["sc"] = float(np.mean(semantic_scores(scorers.sc_encoder, segments, texts)))
    return out


def mean_motion_statistics(motions: Sequence[Motion], beat_align_per_motion: Sequence[float]
                           ) -> dict[str, float]:
    """:mod:`semgest.eval.motion_stats` of each motion, averaged over the items; BeatAlign
    is the one already computed for the table (same beats, the report's sigma)."""
    stats = [{**motion_statistics(m), "beat_align": b}
             for m, b in zip(motions, beat_align_per_motion, strict=True)]
    return {name: float(np.nanmean([s[name] for s in stats])) for name in stats[0]}


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """``{metric: {"mean", "std", "values"}}`` over the runs (``None`` values skipped)."""
    out: dict[str, Any] = {}
    for metric in (*METRICS, *EXTRA_METRICS):
        values = [r[metric] for r in runs if r.get(metric) is not None]
        out[metric] = ({"mean": float(np.mean(values)), "std": float(np.std(values)),
                        "values": values} if values else None)
    return out


def _timeline(result) -> dict[str, Any]:
    tl = getattr(result, "timeline", None)
    tl = tl() if callable(tl) else tl
    return tl if isinstance(tl, dict) else {}


def evaluate_synth(data: str | None = None, *, runs: int = 10, seed: int = 0,
                   out_dir: str | Path | None = "eval-synth",
                   fgd_encoder: str | Path | None = None, sc_encoder: str | Path | None = None,
                   reference: str | None = None, models: Any = None, model_dir: str | None = None,
                   library: Any = None, max_items: int | None = None,
                   systems: Sequence[str] = tuple(SYSTEMS), items: list[EvalItem] | None = None,
                   synthesize: Callable[..., Any] | None = None,
                   options_factory: Callable[..., Any] | None = None,
                   scorers: Scorers | None = None, sigma: float = 0.3,
                   option_overrides: dict[str, Any] | None = None,
                   naive_adapter: str | Path | None = None,
                   progress: bool = True) -> dict[str, Any]:
    """Run the Table 2 evaluation; write ``results.json``, ``report.md`` and PNG plots into
    ``out_dir`` (unless ``None``) and return the results (what ``--json`` prints).

    ``naive_adapter``: the naive-scheme retriever adapter of the naive-indexer row (left
    out, with a note in ``omitted``, when ``None``). Without ``scorers``, FGD and SC use
    ``fgd_encoder`` / ``sc_encoder`` or else the packaged own-data encoders.

    ``synthesize(audio, *, words=..., models=..., library=..., options=...)`` defaults to
    :func:`semgest.synth.run.synthesize`, ``options_factory(**kwargs)`` to its
    ``SynthOptions``; ``models`` (or ``model_dir``) is loaded once and passed to each call.
    ``option_overrides`` (e.g. ``{"retriever": "embedding"}``) go to every system's options.
    """
    systems, omitted = plan_systems(systems, naive_adapter)
    if runs < 1:
        raise SemgestError(f"runs must be at least 1, got {runs}")
    if items is None:
        if data is None:
            raise SemgestError("give the test data (--data SPEC)")
        items = load_test_items(data, max_items=max_items, work_dir=out_dir)
    if not items:
        raise SemgestError("no test items")
    if systems and (synthesize is None or options_factory is None):
        synthesize = synthesize or synthesize_one
        options_factory = options_factory or SynthOptions
        if models is None:
            models = load_models(model_dir, library=library)
    if scorers is None:
        fgd_encoder = fgd_encoder or packaged_encoder("fgd")
        sc_encoder = sc_encoder or packaged_encoder("sc")
        scorers = load_scorers(fgd_encoder, sc_encoder, reference)
    has_gt = all(it.motion is not None for it in items)
    real_segments = _real_segments(items, scorers, has_gt)
    per_run: dict[str, list[dict[str, Any]]] = {}
    if has_gt:
        gt = score_motions(items, [it.motion for it in items], scorers, None, sigma)
        gt["fgd"] = None  # the paper's "-": the reference itself
        per_run["ground_truth"] = [gt]
    synthesis = _Synthesis(synthesize, options_factory, models, library, naive_adapter,
                           option_overrides or {})
    examples: dict[str, Motion] = {}
    with tqdm(total=runs * len(systems) * len(items), desc="eval synth", unit="synth",
              disable=not progress) as bar:
        for system in systems:
            per_run[system] = []
            for r in range(runs):
                motions, gestures = synthesis.motions(items, system, seed + r, bar)
                examples.setdefault(system, motions[0])
                scores = score_motions(items, motions, scorers, real_segments, sigma, gestures)
                per_run[system].append({**scores, "seed": seed + r})
    table = {name: summarise(rs) for name, rs in per_run.items()}
    result = {
        "data": data, "items": len(items), "max_items": max_items, "runs": runs, "seed": seed,
        "segments": sum(len(it.sentence_spans()) for it in items),
        "ground_truth": has_gt, "fgd_real_side": ("ground truth" if has_gt else
                                                  (reference if real_segments else None)),
        "fgd_encoder": str(fgd_encoder) if fgd_encoder else None,
        "sc_encoder": str(sc_encoder) if sc_encoder else None,
        "encoders": {"fgd": describe_encoder(fgd_encoder), "sc": describe_encoder(sc_encoder)},
        "naive_adapter": str(naive_adapter) if naive_adapter else None,
        "omitted": omitted,
        "beat_align_sigma_s": sigma, "option_overrides": option_overrides or {},
        "table": table, "per_run": per_run, "motion_statistics": _mean_statistics(per_run),
    }
    if out_dir is not None:
        _write_results(result, out_dir, items, examples, has_gt)
    return result


@dataclass
class _Synthesis:
    """How each item of a system's run is synthesised."""

    synthesize: Callable[..., Any]
    options_factory: Callable[..., Any]
    models: Any
    library: Any
    naive_adapter: str | Path | None
    overrides: dict[str, Any]

    def motions(self, items: list[EvalItem], system: str, seed: int,
                bar) -> tuple[list[Motion], list[int]]:
        """Each item's motion and number of placed gestures."""
        motions, gestures = [], []
        for item in items:
            options = self.options_factory(**{**system_options(system, self.naive_adapter),
                                              **self.overrides}, seed=seed)
            result = self.synthesize(item.audio, words=item.words, models=self.models,
                                     library=self.library, options=options)
            motions.append(result.motion)
            gestures.append(len(_timeline(result).get("gestures", [])))
            bar.update(1)
        return motions, gestures


def _real_segments(items: list[EvalItem], scorers: Scorers, has_gt: bool):
    """The real side of FGD: the items' own motion cut into sentences, else the scorers'
    reference segments (None when there are neither)."""
    if has_gt:
        return [seg for it in items for seg, _ in cut_segments(it.motion, it.sentence_spans())]
    return scorers.reference_segments or None


def _mean_statistics(per_run: dict[str, list[dict[str, Any]]]) -> dict[str, dict[str, float]]:
    return {name: {k: float(np.mean([r["motion_statistics"][k] for r in rs]))
                   for k in rs[0]["motion_statistics"]}
            for name, rs in per_run.items() if rs}


def _write_results(result: dict[str, Any], out_dir: str | Path, items: list[EvalItem],
                   examples: dict[str, Motion], has_gt: bool) -> None:
    """``report.md`` with its plots and ``results.json`` into ``out_dir``."""
    if has_gt:
        examples = {"ground_truth": items[0].motion, **examples}
    result["report"] = str(write_report(result, out_dir, example_item=items[0],
                                        example_motions=examples))
    write_text_atomic(Path(out_dir) / "results.json", json.dumps(result, indent=1) + "\n")
