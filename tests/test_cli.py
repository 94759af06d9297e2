import argparse
import json
import subprocess
import sys
import time

import numpy as np
import pytest
import soundfile as sf

from semgest.cli import build_parser, main
from semgest.motion import Motion, Skeleton, load_bvh, save_bvh

ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
JOINT_CHANNELS = ("Zrotation", "Xrotation", "Yrotation")


@pytest.fixture
def small_bvh(tmp_path):
    skel = Skeleton(
        ["Hips", "Chest", "RightWrist", "RightFinger1"],
        [-1, 0, 1, 2],
        [[0, 90, 0], [0, 20, 0], [-30, 0, 0], [-8, 0, 0]],
        [ROOT_CHANNELS, JOINT_CHANNELS, JOINT_CHANNELS, JOINT_CHANNELS],
        {3: np.array([-3.0, 0, 0])},
    )
    frames = 60
    rots = np.zeros((frames, 4, 4))
    rots[..., 3] = 1.0
    root = np.tile([0.0, 90.0, 0.0], (frames, 1))
    path = tmp_path / "small.bvh"
    save_bvh(Motion(skel, 60.0, root, rots), path)
    return path


def test_motion_info_json_has_the_documented_keys(small_bvh, capsys):
    assert main(["motion", "info", str(small_bvh), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["joints"] == 4
    assert info["finger_joints"] == 1
    assert info["frames"] == 60
    assert info["fps"] == 60.0
    assert info["seconds"] == pytest.approx(1.0)


def test_motion_convert_resamples(small_bvh, tmp_path, capsys):
    out = tmp_path / "half.bvh"
    assert main(["motion", "convert", str(small_bvh), str(out), "--fps", "30"]) == 0
    converted = load_bvh(out)
    assert converted.fps == 30.0
    assert converted.num_frames == 30


def test_motion_convert_to_a_standard_rig_as_glb(tmp_path, capsys):
    from semgest.motion.files import load_motion
    from semgest.motion.skeletons import default_skeleton

    skel = default_skeleton()
    rots = np.zeros((10, len(skel), 4))
    rots[..., 3] = 1.0
    save_bvh(Motion(skel, 30.0, np.tile(skel.offsets[0], (10, 1)), rots), tmp_path / "a.bvh")
    out = tmp_path / "ue5.glb"
    assert main(["motion", "convert", str(tmp_path / "a.bvh"), str(out), "--to-skeleton",
                 "ue5"]) == 0
    assert "10 frames at 30 fps" in capsys.readouterr().out
    assert "upperarm_l" in load_motion(out).skeleton.names


def test_bad_file_gives_one_line_naming_it_and_exit_code_2(tmp_path, capsys):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    assert main(["motion", "info", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "broken.bvh" in err and "line 4" in err
    assert len(err.splitlines()) == 1


def test_convert_refuses_an_unknown_output_type_and_writes_nothing(small_bvh, tmp_path, capsys):
    out = tmp_path / "out.xyz"
    assert main(["motion", "convert", str(small_bvh), str(out)]) == 2
    assert not out.exists()
    assert ".bvh, .glb, .npz, .fbx" in capsys.readouterr().err


def _all_parsers(parser, path=("semgest",)):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _all_parsers(sub, (*path, name))


def test_every_option_and_argument_has_help():
    missing = []
    for path, parser in _all_parsers(build_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction | argparse._SubParsersAction):
                continue
            if action.help is None:
                missing.append(" ".join(path) + " " + (action.option_strings or [action.dest])[0])
    assert not missing, "no help text: " + ", ".join(missing)


def test_former_spellings_still_work_but_are_hidden(capsys):
    parse = build_parser().parse_args
    args = parse(["synth", "a.wav", "--retriever", "embedding", "--density", "1"])
    assert args.backend == "embedding" and args.density == 1.0
    args = parse(["retrieve", "hi", "--bias", "0.5"])
    assert args.density == 0.5
    with pytest.raises(SystemExit):
        main(["synth", "--help"])
    shown = capsys.readouterr().out
    assert "--backend" in shown and "--retriever" not in shown and "--base-url" in shown


def test_a_closed_pipe_is_not_a_traceback():
    run = subprocess.run(f"{sys.executable} -m semgest library list | true", shell=True,
                         capture_output=True, text=True)
    assert "Traceback" not in run.stderr and "BrokenPipe" not in run.stderr


def test_warnings_are_plain_sentences(capsys):
    from semgest.cli import _show_warning

    _show_warning(UserWarning("no transcript: rhythmic gestures only"), UserWarning, "x.py", 1)
    assert capsys.readouterr().err == "semgest: warning: no transcript: rhythmic gestures only\n"


def test_synth_checks_its_inputs_before_loading_models(tmp_path, capsys, monkeypatch):
    import semgest.commands.synth as synth_commands

    def no_loading(*args, **kwargs):
        raise AssertionError("models were loaded before the inputs were checked")

    monkeypatch.setattr(synth_commands, "load_models", no_loading)
    assert main(["synth", str(tmp_path / "missing.wav")]) == 2
    assert "missing.wav" in capsys.readouterr().err
    audio = tmp_path / "talk.wav"
    sf.write(audio, np.zeros(1600, dtype=np.float32), 16000)
    assert main(["synth", str(audio), "--transcript", str(tmp_path / "none.TextGrid")]) == 2
    assert "none.TextGrid" in capsys.readouterr().err
    assert main(["synth", str(audio), "--transcript", str(audio), "--text", "hi"]) == 2
    assert "not several" in capsys.readouterr().err


def test_align_names_a_missing_transcript(tmp_path, capsys):
    import soundfile

    wav = tmp_path / "speech.wav"
    soundfile.write(wav, np.zeros(16000, dtype=np.float32), 16000)
    assert main(["align", str(wav), str(tmp_path / "missing.txt")]) == 2
    assert "missing.txt" in capsys.readouterr().err


def test_library_show_unknown_gesture_is_a_clean_error(capsys):
    assert main(["library", "show", "no_such_gesture"]) == 2
    assert "no_such_gesture" in capsys.readouterr().err


def test_library_list_counts_the_shipped_gestures(capsys):
    assert main(["library", "list"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1].endswith("gestures")


def test_ctrl_c_exits_at_once_even_with_a_busy_thread(tmp_path):
    code = (
        "import threading, time\n"
        "from semgest import cli\n"
        "def busy(args):\n"
        "    threading.Thread(target=time.sleep, args=(60,)).start()\n"
        "    raise KeyboardInterrupt\n"
        "cli._motion_info = busy\n"
        "cli.main(['motion', 'info', 'x.bvh'])\n"
    )
    started = time.perf_counter()
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=50)
    assert run.returncode == 130 and "semgest: interrupted" in run.stderr
    assert time.perf_counter() - started < 30  # not joined with the 60 s thread
