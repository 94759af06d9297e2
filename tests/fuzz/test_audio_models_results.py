"""Audio files, model folders, LoRA adapter folders and result folders under bad input."""

from __future__ import annotations

import json
import shutil
import struct

import numpy as np
import pytest
import soundfile as sf
from fuzz_tools import attempt, mutate, rng_bytes, write_json
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from semgest.audio.io import audio_info, load_audio
from semgest.errors import SemgestError

FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


# -- audio -----------------------------------------------------------------------------------
def wav_bytes(samples: np.ndarray, rate: int = 16000, subtype: str = "PCM_16") -> bytes:
    import io

    buf = io.BytesIO()
    sf.write(buf, samples, rate, subtype=subtype, format="WAV")
    return buf.getvalue()


def patched_rate(data: bytes, rate: int) -> bytes:
    return data[:24] + struct.pack("<I", rate) + data[28:]


TONE = np.sin(np.linspace(0, 200, 1600)).astype(np.float32) * 0.3
HAND_MADE_AUDIO = {
    "empty": b"",
    "text": b"this is not audio",
    "header only": wav_bytes(TONE)[:44],
    "truncated": wav_bytes(TONE)[:500],
    "rate 1 Hz": patched_rate(wav_bytes(TONE), 1),
    "rate 4 GHz": patched_rate(wav_bytes(TONE), 4_000_000_000),
    "nan float": wav_bytes(np.full(1600, np.nan, np.float32), subtype="FLOAT"),
    "random": rng_bytes(0, 5000),
}


@pytest.mark.parametrize("name", sorted(HAND_MADE_AUDIO))
def test_audio_hand_made(tmp_path, name):
    path = tmp_path / "a.wav"
    path.write_bytes(HAND_MADE_AUDIO[name])
    result = attempt("audio", load_audio, path)
    # libsndfile reads what a cut wav holds, as players do
    assert isinstance(result, SemgestError) or name == "truncated", name


@pytest.mark.parametrize("samples", [np.zeros(16000, np.float32), TONE[:3],
                                     np.tile(TONE[:, None], (1, 8))])
def test_audio_silent_tiny_and_many_channels_load(tmp_path, samples):
    path = tmp_path / "a.wav"
    path.write_bytes(wav_bytes(samples))
    y = attempt("audio", load_audio, path)
    assert y.ndim == 1 and np.isfinite(y).all()


@FUZZ
@given(st.integers(0, 2**32 - 1))
def test_audio_mutated(tmp_path_factory, seed):
    path = tmp_path_factory.mktemp("a") / "a.wav"
    path.write_bytes(mutate(wav_bytes(TONE), seed))
    result = attempt("audio", lambda p: (audio_info(p), load_audio(p)), path)
    if not isinstance(result, SemgestError):
        assert np.isfinite(result[1]).all()


def test_tts_output_container_follows_its_name(tmp_path):
    from semgest.audio.tts import output_container

    assert output_container(tmp_path / "x.mp3") == ("MP3", "MPEG_LAYER_III")
    assert output_container(tmp_path / "x.WAV")[0] == "WAV"
    with pytest.raises(SemgestError, match="must end in"):
        output_container(tmp_path / "x.aac")


# -- model folders ---------------------------------------------------------------------------
def load_tokenizer(folder):
    from semgest.tokenizer import GestureTokenizer

    return GestureTokenizer.from_pretrained(folder)


def load_generator(folder):
    from semgest.generator import GestureGenerator

    return GestureGenerator.from_pretrained(folder)


def damaged(source, target, damage):
    shutil.copytree(source, target)
    damage(target)
    return target


def set_config(**changes):
    def apply(folder):
        meta = json.loads((folder / "config.json").read_text())
        meta["config"].update(changes)
        write_json(folder / "config.json", meta)
    return apply


def nan_weights(folder):
    from safetensors.torch import load_file, save_file

    state = load_file(str(folder / "model.safetensors"))
    first = next(k for k, v in state.items() if v.is_floating_point())
    state[first] = state[first] * float("nan")
    save_file(state, str(folder / "model.safetensors"))


def truncate(name):
    def apply(folder):
        data = (folder / name).read_bytes()
        (folder / name).write_bytes(data[: len(data) // 2])
    return apply


def replace_file(name, data: bytes):
    def apply(folder):
        (folder / name).write_bytes(data)
    return apply


def symlink_out(name):
    def apply(folder):
        outside = folder.parent / f"outside-{folder.name}"
        (folder / name).rename(outside)
        (folder / name).symlink_to(outside)
    return apply


def pickle_only(folder):
    (folder / "model.safetensors").unlink()
    (folder / "pytorch_model.bin").write_bytes(b"\x80\x04K\x01.")


MODEL_DAMAGE = {
    "huge width": set_config(width=2**40),
    "huge n_embd": set_config(n_embd=2**20),
    "width string": set_config(width="512"),
    "negative": set_config(downsample=-8),
    "nan weights": nan_weights,
    "truncated weights": truncate("model.safetensors"),
    "config not utf-8": replace_file("config.json", b'{"format": "\xff\xfe"}'),
    "config deep": replace_file("config.json", b"[" * 100_000 + b"]" * 100_000),
    "config empty": replace_file("config.json", b""),
    "weights symlinked out": symlink_out("model.safetensors"),
    "pickle only": pickle_only,
    "no config": lambda folder: (folder / "config.json").unlink(),
}


@pytest.mark.parametrize("part", ["tokenizer", "generator"])
@pytest.mark.parametrize("name", sorted(MODEL_DAMAGE))
def test_model_folder_damaged(tiny_models, tmp_path, part, name):
    folder = damaged(tiny_models / part, tmp_path / part, MODEL_DAMAGE[name])
    loader = load_tokenizer if part == "tokenizer" else load_generator
    result = attempt("model folder", loader, folder)
    applies = not (name in ("huge width",) and part == "generator") and \
        not (name == "huge n_embd" and part == "tokenizer")
    if applies:
        assert isinstance(result, SemgestError), f"{part}: {name} was accepted"


@FUZZ
@given(st.integers(0, 2**32 - 1))
def test_model_config_mutated(tiny_models, tmp_path_factory, seed):
    folder = tmp_path_factory.mktemp("m") / "tokenizer"
    shutil.copytree(tiny_models / "tokenizer", folder)
    config = folder / "config.json"
    config.write_bytes(mutate(config.read_bytes(), seed))
    attempt("model folder", load_tokenizer, folder)


# -- LoRA adapter folders (checked before peft or a base model is touched) -----------------------
@pytest.fixture(scope="module")
def adapter(tmp_path_factory):
    import torch
    from safetensors.torch import save_file

    folder = tmp_path_factory.mktemp("adapter") / "adapter"
    folder.mkdir()
    write_json(folder / "adapter_config.json", {"peft_type": "LORA", "r": 4, "lora_alpha": 8,
                                                "target_modules": ["q_proj"]})
    save_file({"base_model.model.q_proj.lora_A.weight": torch.zeros(4, 8)},
              str(folder / "adapter_model.safetensors"))
    return folder


def check_adapter(folder):
    from semgest.retrieval.local import check_adapter_folder

    return check_adapter_folder(folder)


ADAPTER_DAMAGE = {
    "no weights": lambda f: (f / "adapter_model.safetensors").unlink(),
    "pickle weights": lambda f: ((f / "adapter_model.safetensors").unlink(),
                                 (f / "adapter_model.bin").write_bytes(b"\x80\x04K\x01.")),
    "truncated weights": truncate("adapter_model.safetensors"),
    "bad json": replace_file("adapter_config.json", b'{"r": '),
    "not lora": replace_file("adapter_config.json", b'{"peft_type": "PROMPT_TUNING"}'),
    "huge rank": replace_file("adapter_config.json",
                              b'{"peft_type": "LORA", "r": 1e12, "target_modules": ["q"]}'),
    "no config": lambda f: (f / "adapter_config.json").unlink(),
    "weights symlinked out": symlink_out("adapter_model.safetensors"),
}


@pytest.mark.parametrize("name", sorted(ADAPTER_DAMAGE))
def test_adapter_folder_damaged(adapter, tmp_path, name):
    folder = damaged(adapter, tmp_path / "adapter", ADAPTER_DAMAGE[name])
    err = attempt("adapter folder", check_adapter, folder)
    assert isinstance(err, SemgestError), name
    if name == "pickle weights":
        assert "safetensors" in str(err) and "convert" in str(err)


def test_adapter_by_bare_name_is_not_looked_up(adapter, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    err = attempt("adapter folder", check_adapter, "HuggingFaceTB/some-adapter")
    assert isinstance(err, SemgestError) and "never from a hub" in str(err)
    assert check_adapter(adapter) == adapter


# -- result folders for edit -----------------------------------------------------------------
@pytest.fixture()
def result(tmp_path):
    folder = tmp_path / "result"
    folder.mkdir()
    (folder / "speech.wav").write_bytes(wav_bytes(TONE))
    words = [{"word": "hello", "start": 0.0, "end": 0.04}, {"word": "you", "start": 0.05,
                                                            "end": 0.09}]
    gesture = {"id": "wave", "label": "WAVE", "word_index": 0, "trigger_word": "hello",
               "word_mid": 0.02, "merge_time": 0.02, "start": 0.0, "end": 1.0,
               "snapped_to_beat": False}
    write_json(folder / "timeline.json", {"duration_s": 0.1, "words": words, "beats": [0.05],
                                          "gestures": [gesture], "speech_file": "speech.wav",
                                          "options": {"ramp_seconds": 0.2}})
    write_json(folder / "tokens.json", {"rhythmic": {"body": [[1, 2]], "hands": [[3, 4]],
                                                     "num_frames": 16, "fps": 60.0}})
    return folder


def tamper(file, change):
    def apply(folder):
        data = json.loads((folder / file).read_text())
        change(data)
        (folder / file).write_text(json.dumps(data))
    return apply


RESULT_TAMPERING = {
    "speech absolute": tamper("timeline.json", lambda d: d.update(speech_file="/etc/hostname")),
    "speech climbs": tamper("timeline.json", lambda d: d.update(speech_file="../../x.wav")),
    "duration string": tamper("timeline.json", lambda d: d.update(duration_s="10")),
    "duration nan": replace_file("timeline.json", b'{"duration_s": NaN}'),
    "huge ramp": tamper("timeline.json", lambda d: d["options"].update(ramp_seconds=1e9)),
    "ramp string": tamper("timeline.json", lambda d: d["options"].update(ramp_seconds="x")),
    "gesture nan": tamper("timeline.json", lambda d: d["gestures"][0].update(start=None)),
    "word index out": tamper("timeline.json", lambda d: d["gestures"][0].update(word_index=99)),
    "tokens mismatched": tamper("tokens.json", lambda d: d["rhythmic"].update(hands=[[1]])),
    "tokens ragged": tamper("tokens.json", lambda d: d["rhythmic"].update(body=[[1], [1, 2]])),
    "tokens huge": tamper("tokens.json", lambda d: d["rhythmic"].update(body=[[10**30, 1]])),
    "timeline list": replace_file("timeline.json", b"[]"),
    "timeline not utf-8": replace_file("timeline.json", b"\xff\xfe{}"),
}


def load_result(folder):
    from semgest.edit.result import load_result as load

    return load(folder)


def test_untampered_result_loads(result):
    assert attempt("result folder", load_result, result).speech.name == "speech.wav"


@pytest.mark.parametrize("name", sorted(RESULT_TAMPERING))
def test_result_tampered(result, name):
    RESULT_TAMPERING[name](result)
    err = attempt("result folder", load_result, result)
    assert isinstance(err, SemgestError), name


def test_result_speech_symlinked_out_is_refused(result, tmp_path):
    secret = tmp_path / "secret.wav"
    secret.write_bytes(wav_bytes(TONE))
    (result / "speech.wav").unlink()
    (result / "speech.wav").symlink_to(secret)
    err = attempt("result folder", load_result, result)
    assert isinstance(err, SemgestError) and "outside" in str(err)
