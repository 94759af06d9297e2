from pathlib import Path

from semgest.cache import cache_root
from semgest.library.embedding import default_cache_dir as embeddings_dir
from semgest.library.tokens import default_cache_dir as tokens_dir
from semgest.retrieval.local import derived_root
from semgest.similar.match import default_cache_dir as motion_base_dir


def test_semgest_cache_wins(monkeypatch, tmp_path):
    monkeypatch.setenv("SEMGEST_CACHE", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_root() == tmp_path / "mine"


def test_xdg_then_home(monkeypatch, tmp_path):
    monkeypatch.delenv("SEMGEST_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_root() == tmp_path / "xdg" / "semgest"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_root() == tmp_path / "home" / ".cache" / "semgest"


def test_every_cache_lies_under_the_root(monkeypatch, tmp_path):
    monkeypatch.delenv("SEMGEST_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    root = tmp_path / "semgest"
    for folder in (motion_base_dir(), embeddings_dir(), tokens_dir(), derived_root()):
        assert Path(folder).is_relative_to(root), folder
