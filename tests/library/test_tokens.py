"""The token library: stroke windows encoded once, cached, invalidated by the tokenizer."""

from dataclasses import replace

import numpy as np
import pytest

from semgest.library import load_library
from semgest.library.tokens import TokenLibrary, stroke_window
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.tokenizer import GestureTokenizer, get_preset


@pytest.fixture(scope="module")
def library():
    return load_library()


def _tokenizer(library, seed: int = 0) -> GestureTokenizer:
    import torch

    torch.manual_seed(seed)
    motion = library.motion("thumbs_up")
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    tok = GestureTokenizer(replace(get_preset("tiny").model), motion.skeleton, stats)
    tok.encode(motion)  # initialises the codebooks
    return tok


def test_stroke_window_is_centred_and_kept_inside_the_clip():
    assert stroke_window((1.0, 1.4), 3.0) == pytest.approx((0.7, 1.7))
    assert stroke_window((0.0, 0.2), 3.0) == pytest.approx((0.0, 1.0))
    assert stroke_window((2.8, 3.0), 3.0) == pytest.approx((2.0, 3.0))
    assert stroke_window(None, 0.6) == (0.0, 0.6)


def test_tokens_cover_one_second_of_stroke(library, tmp_path):
    tok = _tokenizer(library)
    tokens = TokenLibrary(library, tok, cache_dir=tmp_path).tokens("thumbs_up", 0)
    expected = int(np.ceil(tok.config.fps / tok.config.downsample))
    assert tokens.num_tokens == expected
    assert tokens.codes["body"].shape[0] == tok.config.codebooks
    assert tokens.latents["hands"].shape[0] == expected
    start, end = tokens.window
    stroke = library.stroke("thumbs_up", 0)
    assert end - start == pytest.approx(1.0)
    assert start <= stroke[0] + 1e-9 or end >= stroke[1] - 1e-9  # the window meets the stroke


def test_cache_is_reused_and_keyed_by_the_tokenizer(library, tmp_path):
    tok = _tokenizer(library)
    first = TokenLibrary(library, tok, cache_dir=tmp_path).tokens("count_three", 1)
    files = list(tmp_path.rglob("*.safetensors"))
    assert len(files) == 1
    again = TokenLibrary(library, tok, cache_dir=tmp_path).tokens("count_three", 1)
    assert np.array_equal(first.codes["hands"], again.codes["hands"])
    assert np.allclose(first.latents["body"], again.latents["body"])
    assert len(list(tmp_path.rglob("*.safetensors"))) == 1  # read back, not re-encoded

    other = _tokenizer(library, seed=1)
    TokenLibrary(library, other, cache_dir=tmp_path).tokens("count_three", 1)
    assert len(list(tmp_path.rglob("*.safetensors"))) == 2  # a new tokenizer, a new entry


def test_a_damaged_cache_entry_is_re_encoded(library, tmp_path):
    tok = _tokenizer(library)
    TokenLibrary(library, tok, cache_dir=tmp_path).tokens("wave_hello", 0)
    (entry,) = tmp_path.rglob("*.safetensors")
    entry.write_bytes(b"garbage")
    tokens = TokenLibrary(library, tok, cache_dir=tmp_path).tokens("wave_hello", 0)
    assert tokens.num_tokens > 0
