"""Fixtures for the similar-gesture search: the shipped library, a tiny tokenizer, a folder
base."""

from __future__ import annotations

from pathlib import Path

import pytest

from fakes.similar import GESTURE, PASTE_AT, paste, tiny_tokenizer, wobble
from semgest.library import load_library
from semgest.motion import save_bvh


@pytest.fixture(scope="session")
def library():
    return load_library()


@pytest.fixture(scope="session")
def tokenizer(library):
    import torch

    torch.set_num_threads(1)
    return tiny_tokenizer([library.motion(GESTURE), wobble(300, 1), wobble(300, 2)])


@pytest.fixture(scope="session")
def base_folder(tmp_path_factory, library) -> Path:
    """Three BVH files of random motion; ``b_pasted`` has the gesture's clip at PASTE_AT."""
    folder = tmp_path_factory.mktemp("base")
    clip = library.motion(GESTURE)
    save_bvh(wobble(480, 11), folder / "a_plain.bvh")
    save_bvh(paste(wobble(600, 12), clip, PASTE_AT), folder / "b_pasted.bvh")
    save_bvh(wobble(420, 13), folder / "c_plain.bvh")
    return folder
