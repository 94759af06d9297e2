"""The ``semgest`` command line: argument parsing; the work lives in the stages and the text
that commands print in :mod:`semgest.commands`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from semgest.errors import SemgestError, printable
from semgest.threads import THREADS_ENV, configured_threads

# the rigs of semgest.motion.rigs.RIG_NAMES, listed here so --help needs no imports
RIG_CHOICES = ["default", "mixamo", "ue5", "unity-humanoid", "smplx"]


def _motion_info(args: argparse.Namespace) -> None:
    from semgest.motion.files import load_motion

    motion = load_motion(args.file)
    skel = motion.skeleton
    info = {
        "file": str(args.file),
        "joints": len(skel),
        "finger_joints": len(skel.finger_joints),
        "frames": motion.num_frames,
        "fps": motion.fps,
        "seconds": motion.seconds,
        "joint_names": skel.names,
        "finger_joint_names": [skel.names[j] for j in skel.finger_joints],
    }
    if args.json:
        print(json.dumps(info))
        return
    print(f"{printable(info['file'])}: {info['frames']} frames at {info['fps']:g} fps "
          f"({info['seconds']:.2f} s)")
    print(f"{info['joints']} joints, {info['finger_joints']} of them finger joints")
    print("joints: " + printable(", ".join(skel.names)))


def _motion_convert(args: argparse.Namespace) -> None:
    from semgest.motion.files import convert_motion

    motion = convert_motion(args.input, args.output, skeleton=args.to_skeleton, fps=args.fps,
                            units=args.units)
    print(f"wrote {args.output}: {motion.num_frames} frames at {motion.fps:g} fps, "
          f"{len(motion.skeleton)} joints")


def _parse_frames(text: str) -> list[int]:
    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise SemgestError(
            f"--frames must be comma-separated frame numbers, got {text!r}"
        ) from None


def _render(args: argparse.Namespace) -> None:
    from semgest.motion.files import load_motion
    from semgest.render import render_contact_sheet, render_video

    motion = load_motion(args.motion)
    compare = load_motion(args.compare) if args.compare else None
    labels = [Path(args.motion).name, Path(args.compare).name] if compare is not None else None
    view = args.view or ("full" if compare is not None else "upper")
    out = Path(args.output)
    if args.frames:
        if out.suffix.lower() != ".png":
            raise SemgestError("a contact sheet (--frames) is written as PNG", out)
        frames = _parse_frames(args.frames)
        bad = [f for f in frames if not 0 <= f < motion.num_frames]
        if bad:
            raise SemgestError(f"frame {bad[0]} is outside 0..{motion.num_frames - 1}", args.motion)
        render_contact_sheet(motion, frames, out, compare=compare, view=view,
                             panel_labels=labels)
    else:
        if out.suffix.lower() != ".mp4":
            raise SemgestError("video output is MP4 (use a .mp4 name, or --frames for a PNG)", out)
        render_video(motion, out, audio=args.audio, compare=compare, fps=args.fps, view=view,
                     labels=labels)
    print(f"wrote {out}")


def _open_library(args: argparse.Namespace):
    from semgest.library import load_library

    return load_library(args.library)


def _library_list(args: argparse.Namespace) -> None:
    from semgest.library.commands import list_text

    print(list_text(_open_library(args)))


def _library_show(args: argparse.Namespace) -> None:
    from semgest.library.commands import show_text

    print(show_text(_open_library(args), args.gesture))


def _library_render(args: argparse.Namespace) -> None:
    from semgest.library.commands import render_gesture

    print(f"wrote {render_gesture(_open_library(args), args.gesture, args.output)}")


def _library_build(args: argparse.Namespace) -> None:
    from semgest.library.commands import build_library

    print(f"wrote {build_library(args.source, args.output)}")


def _library_import_seg(args: argparse.Namespace) -> None:
    from semgest.library.library import TRUSTED_ROOTS_ENV
    from semgest.library.seg_import import import_seg

    result = import_seg(args.seg_dir, args.output, ids=args.ids, seed=args.seed)
    print(f"wrote {result.path}; its clips stay in {args.seg_dir}, so to use the library "
          f"trust that folder: export {TRUSTED_ROOTS_ENV}={Path(args.seg_dir).resolve()}")


def _library_assign_ids(args: argparse.Namespace) -> None:
    from semgest.library.identifiers import assign_ids_in_folder

    print(f"wrote {assign_ids_in_folder(args.library_dir, args.scheme, seed=args.seed)}")


def _library_similar(args: argparse.Namespace) -> None:
    from semgest.commands.library import similar_command

    print(similar_command(args.gesture, args.base, library=args.library,
                          tokenizer_dir=args.tokenizer, threshold=args.threshold, top=args.top,
                          json_out=args.json, add_to=args.add_to, vision_url=args.vision_url,
                          vision_model=args.vision_model, variant=args.variant,
                          parts=tuple(args.parts.split(",")), max_per_file=args.per_clip,
                          centre=args.centre, cache=not args.no_cache,
                          progress=sys.stderr.isatty() and not args.json))


def _add_library_commands(sub) -> None:
    library = sub.add_parser("library", help="the gesture library: list, show, render, import")
    actions = library.add_subparsers(dest="library_command", metavar="ACTION", required=True)

    def action(name: str, func, help: str):
        parser = actions.add_parser(name, help=help)
        parser.set_defaults(func=func)
        return parser

    def with_library(parser):
        parser.add_argument("--library", type=Path, help="library folder (default: shipped)")
        return parser

    with_library(action("list", _library_list, "one line per gesture"))
    show = with_library(action("show", _library_show, "everything about one gesture"))
    show.add_argument("gesture", help="identifier or label")
    render = with_library(action("render", _library_render, "contact sheet of a gesture"))
    render.add_argument("gesture", help="identifier or label")
    render.add_argument("-o", "--output", type=Path, required=True, help="sheet.png")
    build = action("build", _library_build, "solve authored clips to BVH in a new folder")
    build.add_argument("source", type=Path, help="library folder to build from")
    build.add_argument("-o", "--output", type=Path, required=True, help="library folder to write")
    seg = action("import-seg", _library_import_seg, "inventory for a licensed SeG copy")
    seg.add_argument("seg_dir", type=Path, help="folder with SeG_list.xlsx and bvh/")
    seg.add_argument("-o", "--output", type=Path, required=True, help="library folder to write")
    seg.add_argument("--ids", choices=["semantic", "naive"], help="also assign identifiers")
    seg.add_argument("--seed", type=int, default=0, help="random seed of the identifier clustering")
    similar = with_library(action("similar", _library_similar,
                                  "find motion like a gesture in other motion (Sec. 7.4)"))
    similar.add_argument("gesture", help="library gesture identifier")
    similar.add_argument("--in", dest="base", required=True, help="motion base: READER:PATH")
    similar.add_argument("--tokenizer", type=Path,
                         help="tokenizer folder (default: $SEMGEST_TOKENIZER or the demo's)")
    similar.add_argument("--variant", default="0", help="which clip of the gesture")
    similar.add_argument("--threshold", type=float, help="keep matches at most this far")
    similar.add_argument("--top", type=int, help="keep the best K (default 10)")
    similar.add_argument("--per-clip", type=int, help="at most N matches per file")
    similar.add_argument("--parts", default="body,hands", help="body, hands or both")
    similar.add_argument("--centre", action="store_true",
                         help="shift the query by the base's mean minus the library's")
    similar.add_argument("--add-to", type=Path, help="add the matches as clips to this library")
    similar.add_argument("--vision-url", help="OpenAI-compatible vision endpoint (filter)")
    similar.add_argument("--vision-model", help="model name at that endpoint")
    similar.add_argument("--no-cache", action="store_true", help="re-encode the base")
    similar.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ids = action("assign-ids", _library_assign_ids, "give every gesture a digit identifier")
    ids.add_argument("library_dir", type=Path,
                     help="the library folder whose identifiers to rewrite")
    ids.add_argument("--scheme", choices=["semantic", "naive"], default="semantic",
                     help="semantic: similar gestures share identifier prefixes (paper); naive: "
                          "numbered in order")
    ids.add_argument("--seed", type=int, default=0, help="random seed of the clustering")


def _align(args: argparse.Namespace) -> None:
    import warnings

    from semgest.audio.align import align_files

    with warnings.catch_warnings(record=True):
        warnings.simplefilter("ignore")  # the same messages come back in result.warnings
        result = align_files(args.audio, args.transcript, args.output, engine=args.engine)
    for message in result.warnings:
        print(f"semgest: warning: {message}", file=sys.stderr)
    if args.output is None:
        print(json.dumps(result.words.to_json()))
    else:
        print(f"wrote {args.output}: {len(result.words)} words, confidence {result.confidence:.2f}")


def _transcribe(args: argparse.Namespace) -> None:
    from semgest.audio import asr
    from semgest.audio.io import audio_info

    audio_info(args.audio)
    words = asr.transcribe(args.audio, retime=not args.no_retime)
    if args.output is None:
        print(json.dumps(words.to_json()))
        return
    words.save_json(args.output)
    print(f"wrote {args.output}: {len(words)} words")


def _tts(args: argparse.Namespace) -> None:
    from semgest.audio.tts import output_container, tts_to_files

    output_container(args.output)  # a name it cannot write fails before the voice loads
    wav, words = tts_to_files(args.text, args.output, engine=args.engine)
    print(f"wrote {wav} and {words}")


def _add_audio_commands(sub) -> None:
    align = sub.add_parser("align", help="word timings of a transcript by forced alignment")
    align.add_argument("audio", type=Path, help="speech recording (wav, flac, ogg)")
    align.add_argument("transcript", type=Path, help="plain text, TextGrid, JSON, SRT or VTT")
    align.add_argument("-o", "--output", type=Path, help="words.json (default: stdout)")
    align.add_argument("--engine", choices=["auto", "piper", "espeak"], default="auto",
                       help="reference voice: auto = espeak-ng's library (fast), piper if "
                            "it is missing or the match is poor; piper is the most accurate")
    align.set_defaults(func=_align)
    rec = sub.add_parser("transcribe", help="words with times from audio alone, by offline "
                         "speech recognition (Whisper tiny.en; the asr extra)")
    rec.add_argument("audio", type=Path, help="speech recording (wav, flac, ogg, mp3)")
    rec.add_argument("-o", "--output", type=Path, help="words.json (default: stdout)")
    rec.add_argument("--no-retime", action="store_true",
                     help="keep Whisper's word times instead of re-timing the words by "
                          "forced alignment (about 60 ms later at the median)")
    rec.set_defaults(func=_transcribe)
    tts = sub.add_parser("tts", help="synthesise speech, with exact word timings")
    tts.add_argument("text", help="the text to speak")
    tts.add_argument("-o", "--output", type=Path, required=True, help="speech.wav")
    tts.add_argument("--engine", choices=["auto", "piper", "espeak"], default="auto",
                     help="voice: piper (default when installed) or espeak-ng")
    tts.set_defaults(func=_tts)


def _train_tokenizer(args: argparse.Namespace) -> None:
    from semgest.tokenizer.train import train_tokenizer

    out = train_tokenizer(
        args.data, args.output, args.preset, resume=args.resume, max_minutes=args.max_minutes,
        quantizer=args.quantizer, transformer=False if args.no_transformer else None,
        seed=args.seed, init_from=args.init_from, max_steps=args.max_steps,
    )
    print(f"wrote {out}")


def _train_retriever(args: argparse.Namespace) -> None:
    from semgest.retrieval.retriever import train_retriever

    state = train_retriever(args.library, args.output, max_minutes=args.max_minutes,
                          scheme=args.scheme)
    print(json.dumps(state, default=str) if args.json else f"wrote {args.output}")


def _train_generator(args: argparse.Namespace) -> None:
    from semgest.generator.finetune import finetune_generator
    from semgest.generator.train import train_generator

    if args.finetune_semantic:
        if args.init_from is None:
            raise SemgestError("--finetune-semantic needs --init-from BASE_GENERATOR_DIR")
        options = {"plain_mix": args.plain_mix, "keep_weight": args.keep_weight,
                   "max_sentences": args.max_sentences}
        out = finetune_generator(args.init_from, args.output, tokenizer=args.tokenizer,
                                 library=args.library, resume=args.resume,
                                 max_minutes=args.max_minutes, seed=args.seed,
                                 max_steps=args.max_steps,
                                 **{k: v for k, v in options.items() if v is not None})
    elif args.data is None or args.tokenizer is None:
        raise SemgestError("semgest train generator needs --data and --tokenizer "
                           "(or --finetune-semantic --init-from DIR)")
    else:
        out = train_generator(args.data, args.tokenizer, args.output, args.preset,
                              resume=args.resume, max_minutes=args.max_minutes, seed=args.seed,
                              max_steps=args.max_steps)
    print(f"wrote {out}")


def _eval_generator(args: argparse.Namespace) -> None:
    from semgest.generator.evaluate import evaluate_generator

    metrics = evaluate_generator(args.model, args.data, beat_align=not args.no_beat_align,
                                 seed=args.seed)
    print(json.dumps(metrics) if args.json else json.dumps(metrics, indent=1))


def _train_encoder(args: argparse.Namespace) -> None:
    if args.train_command == "fgd-encoder":
        from semgest.eval.fgd import train_fgd_encoder as train
    else:
        from semgest.eval.semantic import train_sc_encoder as train
    out = train(args.data, args.output, args.preset, resume=args.resume,
                max_minutes=args.max_minutes, max_steps=args.max_steps,
                max_clips=args.max_clips, seed=args.seed)
    print(f"wrote {out}")


def _eval_synth(args: argparse.Namespace) -> None:
    from semgest.eval.synth_eval import evaluate_synth

    result = evaluate_synth(
        args.data, runs=args.runs, seed=args.seed, out_dir=args.output, model_dir=args.model,
        library=args.library, fgd_encoder=args.fgd_encoder, sc_encoder=args.sc_encoder,
        reference=args.reference, max_items=args.max_items, naive_adapter=args.naive_adapter,
        option_overrides={"retriever": args.backend} if args.backend else None,
        progress=not args.json)
    if args.json:
        print(json.dumps(result))
        return
    for why in result["omitted"].values():
        print(f"note: the naive-indexer row is left out: {why}", file=sys.stderr)
    print(f"wrote {args.output}/report.md")


def _eval_tokenizer(args: argparse.Namespace) -> None:
    from semgest.tokenizer.evaluate import evaluate_tokenizer

    metrics = evaluate_tokenizer(args.model, args.data, args.split, progress=not args.json)
    print(json.dumps(metrics) if args.json else json.dumps(metrics, indent=1))


def _eval_motion(args: argparse.Namespace) -> None:
    from semgest.eval.motion_stats import evaluate_motion_files, statistics_table

    result = evaluate_motion_files(args.motion, args.reference, args.audio)
    if args.json:
        print(json.dumps(result))
        return
    names = (Path(args.motion).name, Path(args.reference).name if args.reference else "")
    print(statistics_table(result["measures"], names))


def _eval_retriever(args: argparse.Namespace) -> None:
    from semgest.commands.retrieval import eval_retriever_command

    print(eval_retriever_command(args.library, args.split, backend=args.backend,
                                 mode=args.mode, model_dir=args.model, density=args.density,
                                 base_url=args.base_url, model_name=args.model_name,
                                 as_json=args.json, progress=not args.json))


def _retrieve(args: argparse.Namespace) -> None:
    from semgest.commands.retrieval import retrieve_command

    print(retrieve_command(args.text, library=args.library, backend=args.backend,
                           mode=args.mode, model_dir=args.model, as_json=args.json,
                           density=args.density, base_url=args.base_url,
                           model_name=args.model_name))


BACKENDS = ["local", "embedding", "openai"]


def _add_backend_choice(parser, default: str | None = "local") -> None:
    """``--backend`` (``--retriever`` is its former spelling, kept hidden)."""
    helptext = ("gesture retriever: the local LLM, the embedding nearest-neighbour baseline, "
                "or an OpenAI-compatible endpoint (see --base-url)")
    parser.add_argument("--backend", choices=BACKENDS, default=default, help=helptext)
    parser.add_argument("--retriever", dest="backend", choices=BACKENDS, default=default,
                        help=argparse.SUPPRESS)


def _add_density(parser) -> None:
    """``--density`` (``--bias`` is its former spelling, kept hidden)."""
    parser.add_argument("--density", type=float, default=0.0,
                        help="gesture density: a logit bias of the local retriever; "
                             "> 0 places more gestures, < 0 fewer (default 0)")
    parser.add_argument("--bias", dest="density", type=float, default=0.0,
                        help=argparse.SUPPRESS)


def _add_endpoint_options(parser) -> None:
    parser.add_argument("--base-url", help="OpenAI-compatible endpoint (backend openai)")
    parser.add_argument("--model-name", help="model name at that endpoint")


def _add_backend_options(parser) -> None:
    parser.add_argument("--library", type=Path, help="library folder (default: shipped)")
    _add_backend_choice(parser)
    parser.add_argument("--mode", choices=["zero", "few", "finetuned"],
                        help="default: finetuned with --model or the packaged adapter (shipped "
                             "library), else few; zero for --backend openai")
    parser.add_argument("--model", type=Path, help="fine-tuned adapter folder")
    _add_density(parser)
    _add_endpoint_options(parser)
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")


def _add_training_commands(sub) -> None:
    train = sub.add_parser("train", help="train a stage's model")
    what = train.add_subparsers(dest="train_command", metavar="MODEL", required=True)
    _add_train_tokenizer(what)
    _add_train_generator(what)
    _add_train_encoders(what)
    _add_train_retriever(what)


def _add_train_tokenizer(what) -> None:
    """``semgest train tokenizer``."""
    tok = what.add_parser("tokenizer", help="body and hand residual VQ-VAE")
    tok.add_argument("--data", required=True, help="reader:path, e.g. seg:../shared/data/seg")
    tok.add_argument("--preset", choices=["tiny", "demo", "paper"], default="demo",
                     help="model size: tiny (tests), demo (CPU, shipped), paper (GPU)")
    tok.add_argument("-o", "--output", type=Path, required=True,
                     help="folder for checkpoints and the trained model")
    tok.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    tok.add_argument("--max-minutes", type=float, help="stop (with a checkpoint) after this")
    tok.add_argument("--max-steps", type=int,
                     help="the run's length in steps (the learning rate decays over it); "
                          "default: the preset's")
    tok.add_argument("--quantizer", choices=["rvq", "vq"], help="vq: one codebook (ablation)")
    tok.add_argument("--no-transformer", action="store_true", help="convolutions only")
    tok.add_argument("--seed", type=int, help="random seed (default: the preset's)")
    tok.add_argument("--init-from", type=Path,
                     help="start from this trained tokenizer (fine-tune on other data)")
    tok.set_defaults(func=_train_tokenizer)


def _add_train_generator(what) -> None:
    """``semgest train generator``, the semantic fine-tune included."""
    gen = what.add_parser("generator", help="audio-conditioned GPT over motion tokens")
    gen.add_argument("--data", help="reader:path with audio, e.g. beat:DIR")
    gen.add_argument("--tokenizer", type=Path, help="trained tokenizer folder")
    gen.add_argument("--finetune-semantic", action="store_true",
                     help="Sec. 6.2: fine-tune --init-from on library strokes in TTS speech")
    gen.add_argument("--init-from", type=Path, help="the base generator to fine-tune")
    gen.add_argument("--library", type=Path, help="gesture library (default: shipped)")
    gen.add_argument("--plain-mix", type=float,
                     help="share of plain windows per batch (default 0.125; 0 = the paper)")
    gen.add_argument("--keep-weight", type=float,
                     help="weight of the KL to the base's predictions around the strokes "
                          "(default 4; 0 = the paper's merge-interval loss only)")
    gen.add_argument("--max-sentences", type=int, help="annotated sentences to speak")
    gen.add_argument("--preset", choices=["tiny", "demo", "paper"], default="demo",
                     help="model size: tiny (tests), demo (CPU, shipped), paper (GPU)")
    gen.add_argument("-o", "--output", type=Path, required=True,
                     help="folder for checkpoints and the trained model")
    gen.add_argument("--resume", action="store_true",
                     help="continue from the last checkpoint in --output")
    gen.add_argument("--max-minutes", type=float,
                     help="stop after this many minutes (a checkpoint is kept)")
    gen.add_argument("--max-steps", type=int,
                     help="the run's length in steps (default: the preset's)")
    gen.add_argument("--seed", type=int, help="random seed (default: the preset's)")
    gen.set_defaults(func=_train_generator)


def _add_train_encoders(what) -> None:
    """``semgest train fgd-encoder`` and ``sc-encoder``."""
    for name, what_for, default in (
            ("fgd-encoder", "motion autoencoder of the FGD metric", None),
            ("sc-encoder", "contrastive gesture-text encoder of the Semantic Score", "library")):
        enc = what.add_parser(name, help=what_for)
        enc.add_argument("--data", required=default is None, default=default,
                         help="READER:PATH, 'library', or several joined by commas")
        enc.add_argument("-o", "--output", type=Path, required=True,
                         help="folder for the trained encoder")
        enc.add_argument("--preset", choices=["tiny", "demo"], default="demo",
                         help="model size: tiny (tests) or demo (shipped)")
        enc.add_argument("--resume", action="store_true",
                         help="continue from the last checkpoint in --output")
        enc.add_argument("--max-minutes", type=float, help="stop after this many minutes")
        enc.add_argument("--max-steps", type=int, help="stop after this many optimiser steps")
        enc.add_argument("--max-clips", type=int, help="use at most this many clips")
        enc.add_argument("--seed", type=int, help="random seed (default: the preset's)")
        enc.set_defaults(func=_train_encoder)


def _add_train_retriever(what) -> None:
    """``semgest train retriever``."""
    ret = what.add_parser("retriever", help="LoRA fine-tuning of the local LLM")
    ret.add_argument("--library", type=Path, help="library folder (default: shipped)")
    ret.add_argument("-o", "--output", type=Path, required=True, help="folder for the LoRA adapter")
    ret.add_argument("--max-minutes", type=float, default=50.0,
                     help="stop after this many minutes (default 50)")
    ret.add_argument("--scheme", choices=["semantic", "naive"], default="semantic",
                     help="identifiers: semantic (paper) or naive (numbered), for the ablation")
    ret.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ret.set_defaults(func=_train_retriever)


def _add_eval_commands(sub) -> None:
    evaluate = sub.add_parser("eval", help="evaluate a stage's model")
    what = evaluate.add_subparsers(dest="eval_command", metavar="MODEL", required=True)
    tok = what.add_parser("tokenizer", help="reconstruction, jitter, code usage")
    tok.add_argument("--model", type=Path, required=True, help="tokenizer folder")
    tok.add_argument("--data", required=True,
                     help="dataset spec, e.g. seg:../data/seg or corpus:DIR")
    tok.add_argument("--split", default="dev", help="which split to evaluate (default dev)")
    tok.add_argument("--json", action="store_true", help="one JSON object on stdout")
    tok.set_defaults(func=_eval_tokenizer)
    gen = what.add_parser("generator", help="token accuracy and perplexity per level")
    gen.add_argument("--model", type=Path, required=True, help="generator folder")
    gen.add_argument("--data", required=True, help="dataset spec, e.g. corpus:DIR")
    gen.add_argument("--json", action="store_true", help="one JSON object on stdout")
    gen.add_argument("--no-beat-align", action="store_true", help="skip BeatAlign")
    gen.add_argument("--seed", type=int, default=0, help="random seed of the sampling")
    gen.set_defaults(func=_eval_generator)
    _add_eval_synth(what)
    mot = what.add_parser("motion", help="how lifelike a motion is: speed, variety, "
                          "gesture space, head, spine, twist; beside a reference")
    mot.add_argument("motion", type=Path, help="the motion to measure (.bvh or SMPL-X .npz)")
    mot.add_argument("--reference", type=Path, help="a real speaker's motion to compare with")
    mot.add_argument("--audio", type=Path, help="the speech, for BeatAlign")
    mot.add_argument("--json", action="store_true", help="one JSON object on stdout")
    mot.set_defaults(func=_eval_motion)
    ret = what.add_parser("retriever", help="identifier validity, placement F1, density")
    _add_backend_options(ret)
    ret.add_argument("--split", default="test", help="which split to evaluate (default test)")
    ret.set_defaults(func=_eval_retriever)


def _add_eval_synth(what) -> None:
    """``semgest eval synth``: the paper's Table 2."""
    syn = what.add_parser("synth", help="the paper's Table 2: FGD, SC, BeatAlign, diversity")
    syn.add_argument("--data", required=True,
                     help="a dataset with audio (beat2:, synthetic:, ...) or corpus[:test]")
    syn.add_argument("--runs", type=int, default=10,
                     help="syntheses per item, averaged (default 10)")
    syn.add_argument("--seed", type=int, default=0, help="random seed of the first run")
    syn.add_argument("-o", "--output", type=Path, default=Path("eval-synth"),
                     help="report folder (default eval-synth)")
    syn.add_argument("--model", type=Path, help="model folder (default: the packaged demo)")
    syn.add_argument("--library", type=Path, help="gesture library (default: shipped)")
    syn.add_argument("--fgd-encoder", type=Path,
                     help="FGD encoder folder (default: the packaged one, own data only)")
    syn.add_argument("--sc-encoder", type=Path,
                     help="SC encoder folder (default: the packaged one, own data only)")
    syn.add_argument("--naive-adapter", type=Path,
                     help="retriever adapter trained with --scheme naive, for the "
                          "naive-indexer row (left out without one)")
    syn.add_argument("--reference", help="real motion for FGD when --data has none")
    syn.add_argument("--max-items", type=int, help="evaluate at most this many items")
    _add_backend_choice(syn, default=None)
    syn.add_argument("--json", action="store_true", help="one JSON object on stdout")
    syn.set_defaults(func=_eval_synth)


def _add_retrieve_command(sub) -> None:
    """``semgest retrieve``."""
    retrieve = sub.add_parser("retrieve", help="insert gesture identifiers into a transcript")
    retrieve.add_argument("text", help="the sentence(s) to annotate with gestures")
    _add_backend_options(retrieve)
    retrieve.set_defaults(func=_retrieve)


def _synth_options(args: argparse.Namespace):
    from semgest.synth.options import SynthOptions

    return SynthOptions(semantic=not args.no_semantic, beat_snap=not args.no_beat_snap,
                        blend=not args.hard_replace, seed=args.seed, retriever=args.backend,
                        density=args.density, hand_shapes=not args.decoded_hands,
                        library_arms=not args.decoded_arms, asr=not args.no_asr,
                        retriever_url=args.base_url,
                        retriever_model=args.model_name)


def _synth(args: argparse.Namespace) -> int:
    from semgest.commands.synth import synth_command

    if len(args.audio) > 1 or args.audio[0].is_dir():
        return _synth_many(args)
    print(synth_command(args.audio[0], args.output, transcript=args.transcript, text=args.text,
                        model_dir=args.model, library=args.library,
                        options=_synth_options(args), video=not args.no_video,
                        viewer=not args.no_viewer, as_json=args.json,
                        progress=not args.json))
    return 0


def _synth_many(args: argparse.Namespace) -> int:
    from semgest.batch import find_items, report, synth_many

    if args.transcript is not None or args.text is not None:
        raise SemgestError("with several inputs each transcript is found beside its audio "
                           "by name (talk.wav + talk.TextGrid); --transcript/--text take one")
    items = find_items(args.audio, args.output or Path("synth-results"))
    outcomes = synth_many(items, model_dir=args.model, library=args.library,
                          options=_synth_options(args), video=not args.no_video,
                          viewer=not args.no_viewer, jobs=args.jobs, progress=not args.json)
    if args.json:
        print(json.dumps({"results": [{"audio": str(o.item.audio), "out_dir": str(o.item.output),
                                       "error": o.error} for o in outcomes]}))
    else:
        print(report(outcomes))
    return 1 if any(o.error for o in outcomes) else 0


def _demo(args: argparse.Namespace) -> None:
    from semgest.commands.synth import demo_command

    print(demo_command(args.output, video=not args.no_video, viewer=not args.no_viewer,
                       seed=args.seed))


def _add_synthesis_commands(sub) -> None:
    synth = sub.add_parser("synth", help="speech (+ transcript) to gesture animation")
    synth.add_argument("audio", type=Path, nargs="+",
                       help="speech recording (wav, flac, ogg, mp3); several, or folders of "
                            "them, each with its transcript beside it by name, go into "
                            "-o DIR/NAME/")
    synth.add_argument("--transcript", type=Path,
                       help="TextGrid, JSON words, SRT/VTT, or plain text (force-aligned)")
    synth.add_argument("--text", help="the words spoken (force-aligned to the audio)")
    synth.add_argument("-o", "--output", type=Path,
                       help="result folder (default synth-NAME; several inputs: the folder "
                            "of their folders, default synth-results)")
    synth.add_argument("--jobs", type=int, default=1,
                       help="worker processes for several inputs, each loading the models "
                            "(about 1.5 GB each; default 1)")
    synth.add_argument("--library", type=Path, help="gesture library (default: shipped)")
    synth.add_argument("--model", type=Path, help="model folder (default: the packaged demo)")
    synth.add_argument("--seed", type=int, default=0,
                       help="random seed of the rhythmic motion (same seed, same motion)")
    synth.add_argument("--no-asr", action="store_true",
                       help="without --transcript or --text, do not recognise the words: "
                            "rhythmic gestures only")
    synth.add_argument("--no-semantic", action="store_true",
                       help="ablation: rhythmic gestures only")
    synth.add_argument("--no-beat-snap", action="store_true",
                       help="ablation: merge at the trigger word's midpoint, not its beat")
    synth.add_argument("--hard-replace", action="store_true",
                       help="ablation: replace the tokens without the weighted blend")
    synth.add_argument("--decoded-hands", action="store_true",
                       help="the paper's path: gesture fingers as the tokenizer decodes them, "
                            "not the library clip's (which keeps rare hand shapes exact)")
    synth.add_argument("--decoded-arms", action="store_true",
                       help="the paper's path: gesture arms as the tokenizer decodes the "
                            "stroke, not the library clip's (which keeps where the hands go)")
    _add_backend_choice(synth)
    _add_endpoint_options(synth)
    _add_density(synth)
    synth.add_argument("--no-video", action="store_true", help="skip preview.mp4")
    synth.add_argument("--no-viewer", action="store_true", help="skip viewer.html")
    synth.add_argument("--json", action="store_true", help="one JSON object on stdout")
    synth.set_defaults(func=_synth)
    demo = sub.add_parser("demo", help="the packaged models on a bundled sample speech")
    demo.add_argument("-o", "--output", type=Path, default=Path("semgest-demo"),
                      help="result folder (default semgest-demo)")
    demo.add_argument("--seed", type=int, default=0,
                      help="random seed of the rhythmic motion (same seed, same motion)")
    demo.add_argument("--no-video", action="store_true", help="skip preview.mp4")
    demo.add_argument("--no-viewer", action="store_true", help="skip viewer.html")
    demo.set_defaults(func=_demo)


def _edit(args: argparse.Namespace) -> None:
    from semgest.commands.edit import edit_command
    from semgest.edit.result import Edit

    edits = [Edit("remove", index=k) for k in args.remove or []]
    if args.replace is not None:
        if (args.with_gesture is None) == (args.with_clip is None):
            raise SemgestError("--replace needs one of --with ID[:variant] or --with-clip FILE")
        edits.append(Edit("replace", index=args.replace, gesture=args.with_gesture,
                          clip=args.with_clip))
    elif args.with_gesture or args.with_clip:
        raise SemgestError("--with/--with-clip go with --replace K")
    if (args.add is None) != (args.at_word is None):
        raise SemgestError("--add ID needs --at-word N (and --at-word needs --add)")
    if args.add is not None:
        edits.append(Edit("add", gesture=args.add, word=args.at_word))
    print(edit_command(args.result, edits, model_dir=args.model, library=args.library,
                       video=not args.no_video, viewer=not args.no_viewer))


def _add_edit_command(sub) -> None:
    edit = sub.add_parser("edit", help="swap, remove or add gestures in a synth result")
    edit.add_argument("result", type=Path, help="a folder written by semgest synth or demo")
    edit.add_argument("--replace", type=int, metavar="K", help="gesture K of timeline.json")
    edit.add_argument("--with", dest="with_gesture", metavar="ID[:VARIANT]",
                      help="library gesture to put in its place")
    edit.add_argument("--with-clip", metavar="FILE.bvh[:START-END]",
                      help="a clip of a motion file (seconds) to put in its place")
    edit.add_argument("--remove", type=int, action="append", metavar="K",
                      help="remove gesture K of timeline.json (repeatable)")
    edit.add_argument("--add", metavar="ID[:VARIANT]", help="a library gesture to add")
    edit.add_argument("--at-word", type=int, metavar="N", help="its trigger word (0-based)")
    edit.add_argument("--model", type=Path, help="model folder (default: the result's)")
    edit.add_argument("--library", type=Path,
                      help="gesture library (default: the result's, else shipped)")
    edit.add_argument("--no-video", action="store_true", help="skip preview.mp4")
    edit.add_argument("--no-viewer", action="store_true", help="skip viewer.html")
    edit.set_defaults(func=_edit)


def _data_synthetic(args: argparse.Namespace) -> None:
    from semgest.data.synthetic import build_synthetic_corpus

    jitter = {} if args.silence_jitter is None else {"silence_jitter": args.silence_jitter}
    manifest = build_synthetic_corpus(args.output, speakers=args.speakers, share=args.share,
                                      seed=args.seed, max_clips=args.max_clips, **jitter)
    print(f"wrote {args.output}: {manifest['num_clips']} clips, "
          f"{manifest['total_seconds'] / 60:.1f} min of synthetic speech and motion")


def _data_coverage(args: argparse.Namespace) -> None:
    from semgest.data.coverage import build_coverage

    count = build_coverage(args.output, minutes=args.minutes, seed=args.seed,
                           joint_space=args.joint_space)
    print(f"wrote {args.output}: {count} clips of pose-space coverage motion")


def _add_data_commands(sub) -> None:
    data = sub.add_parser("data", help="build datasets")
    what = data.add_subparsers(dest="data_command", metavar="ACTION", required=True)
    syn = what.add_parser("synthetic", help="TTS speech of our corpus + procedural "
                          "rhythmic motion (the demo generator's training data)")
    syn.add_argument("-o", "--output", type=Path, required=True, help="corpus folder to write")
    syn.add_argument("--speakers", type=int, default=3, help="voices/styles (default 3)")
    syn.add_argument("--share", type=float, default=0.4,
                     help="fraction of the train sentences each speaker says")
    syn.add_argument("--seed", type=int, default=0, help="random seed")
    syn.add_argument("--silence-jitter", type=float, metavar="S",
                     help="spread in seconds of each clip's lead-in silence (half of it for "
                     "pauses and the tail; default 1.5); 0: the same silences in every clip")
    syn.add_argument("--max-clips", type=int, help="build at most this many clips")
    cov = what.add_parser("coverage", help="motion through the arms' whole reach with every "
                          "hand shape (the tokenizer's pose coverage; no speech)")
    cov.add_argument("-o", "--output", type=Path, required=True, help="folder to write")
    cov.add_argument("--minutes", type=float, default=30.0, help="how much (default 30)")
    cov.add_argument("--seed", type=int, default=0, help="random seed")
    cov.add_argument("--joint-space", type=float, default=0.0, metavar="FRACTION",
                     help="share of the clips whose every joint's rotation also wanders "
                     "(other rotations than our IK picks for the same pose; default 0)")
    cov.set_defaults(func=_data_coverage)
    syn.set_defaults(func=_data_synthetic)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="semgest",
        description="Speech to rhythmic, semantically meaningful full-body gesture animation.",
    )
    parser.add_argument("--version", action="version", version=_version())
    parser.add_argument("--threads", type=int, metavar="N",
                        help="CPU threads for torch (default $SEMGEST_THREADS, else 1)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    _add_synthesis_commands(sub)
    _add_edit_command(sub)

    motion = sub.add_parser("motion", help="inspect and convert motion files (BVH, GLB, npz, FBX)")
    motion_sub = motion.add_subparsers(dest="motion_command", metavar="ACTION", required=True)
    info = motion_sub.add_parser("info", help="joints, fingers, frames, fps, duration")
    info.add_argument("file", type=Path, help="motion file: .bvh, .glb, .npz (SMPL-X) or .fbx")
    info.add_argument("--json", action="store_true", help="one JSON object on stdout")
    info.set_defaults(func=_motion_info)
    convert = motion_sub.add_parser(
        "convert", help="between .bvh, .glb, .npz (SMPL-X) and .fbx (with Blender); "
                        "retarget to a standard rig; resample")
    convert.add_argument("input", type=Path, help="motion file: .bvh, .glb, .npz or .fbx")
    convert.add_argument("output", type=Path, help="written by its suffix: .bvh, .glb, .npz, .fbx")
    convert.add_argument("--fps", type=float, help="resample to this frame rate")
    convert.add_argument("--to-skeleton", choices=RIG_CHOICES,
                         help="retarget to this rig (names, hierarchy and rest pose)")
    convert.add_argument("--units", choices=["cm", "m"], default="cm",
                         help="length unit of BVH output (default: cm; GLB is always metres)")
    convert.set_defaults(func=_motion_convert)

    render = sub.add_parser("render", help="render a motion to MP4 or a PNG contact sheet")
    render.add_argument("motion", type=Path, help="motion file: .bvh, .glb, .npz (SMPL-X) or .fbx")
    render.add_argument("-o", "--output", type=Path, required=True, help="out.mp4 or sheet.png")
    render.add_argument("--audio", type=Path, help="speech to mux into the video")
    render.add_argument("--compare", type=Path, help="a second motion shown side by side")
    render.add_argument("--frames", help="comma-separated frames for a contact sheet, e.g. 0,30,60")
    render.add_argument("--fps", type=float, help="video frame rate (default: motion's, max 30)")
    render.add_argument("--view", choices=["upper", "full"],
                        help="hips to head, or the whole body with the feet and floor "
                             "(default: full with --compare, else upper)")
    render.set_defaults(func=_render)
    _add_library_commands(sub)
    _add_audio_commands(sub)
    _add_data_commands(sub)
    _add_training_commands(sub)
    _add_eval_commands(sub)
    _add_retrieve_command(sub)
    _add_serve_command(sub)
    _add_live_command(sub)
    return parser


def _serve(args: argparse.Namespace) -> None:
    from semgest.serve import run

    run(args.host, args.port, args.results, model=args.model, library=args.library,
        max_queue=args.max_jobs, max_upload_mb=args.max_upload_mb, video=not args.no_video)


def _add_serve_command(sub) -> None:
    serve = sub.add_parser("serve", help="a local web app: drop speech or type text, watch, "
                           "play the result, download BVH / GLB (and its JSON API)")
    serve.add_argument("--host", default="127.0.0.1",
                       help="address to listen on (default 127.0.0.1: this machine only; "
                            "the app has no login)")
    serve.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    serve.add_argument("--results", type=Path, default=Path("semgest-results"),
                       help="folder for the jobs' results (default semgest-results)")
    serve.add_argument("--max-jobs", type=int, default=4,
                       help="jobs waiting or running at once; more get HTTP 429 (default 4)")
    serve.add_argument("--max-upload-mb", type=float, default=50,
                       help="largest upload in MB (default 50)")
    serve.add_argument("--model", type=Path, help="model folder (default: the packaged demo)")
    serve.add_argument("--library", type=Path, help="gesture library (default: shipped)")
    serve.add_argument("--no-video", action="store_true", help="skip preview.mp4 (faster)")
    serve.set_defaults(func=_serve)


def _live(args: argparse.Namespace) -> None:
    from semgest.commands.live import live_command

    text = live_command(text=args.text, lines=None if args.text is not None else sys.stdin,
                        fmt=args.format, bench=args.bench, as_json=args.json,
                        model_dir=args.model, seed=args.seed, audio=args.audio,
                        semantic=not args.no_semantic, progress=not args.json)
    if text is not None:
        print(text)


def _add_live_command(sub) -> None:
    live = sub.add_parser("live", help="stream gestures as our voice speaks the text, sentence "
                          "by sentence (text from --text or lines on stdin)")
    live.add_argument("--text", help="the text to speak (default: lines from stdin, as an LLM "
                                     "or a script writes them)")
    live.add_argument("--format", choices=["jsonl", "bvh"], default="jsonl",
                      help="JSON lines (a header, a speech record per sentence, one frame a "
                           "line) or BVH frame lines after a HIERARCHY header")
    live.add_argument("--audio", action="store_true",
                      help="include each sentence's speech (base64 WAV) in the stream")
    live.add_argument("--seed", type=int, default=0, help="random seed of the rhythmic motion")
    live.add_argument("--model", type=Path, help="model folder (default: the packaged demo)")
    live.add_argument("--no-semantic", action="store_true", help="rhythmic gestures only")
    live.add_argument("--bench", action="store_true",
                      help="measure instead of streaming: first-frame latency, lead over "
                           "playback, real-time factor, peak memory")
    live.add_argument("--json", action="store_true", help="with --bench: one JSON object")
    live.set_defaults(func=_live)


def _version() -> str:
    from semgest import __version__

    return f"semgest {__version__}"


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one plain sentence on stderr, without Python's class and file names."""
    print(f"semgest: warning: {message}", file=file or sys.stderr)


def main(argv: list[str] | None = None) -> int:
    import os
    import warnings

    # transformers' notice about its own cache API is for us, not for the user.
    warnings.filterwarnings("ignore", message=".*past_key_values.*", category=FutureWarning)
    warnings.showwarning = _show_warning
    args = build_parser().parse_args(argv)
    try:
        if args.threads is not None:  # read where torch starts (semgest.threads)
            os.environ[THREADS_ENV] = str(configured_threads(args.threads))
        status = args.func(args)
        sys.stdout.flush()
    except SemgestError as exc:
        print(f"semgest: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # The stack has unwound (staged outputs removed); exit now rather than join the
        # background threads, which may sit in a long native call.
        print("semgest: interrupted", file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    except BrokenPipeError:
        # The reader went away (``semgest library list | head``): not an error of ours.
        # Point stdout at /dev/null so the interpreter's final flush does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return status if isinstance(status, int) else 0


if __name__ == "__main__":
    sys.exit(main())
