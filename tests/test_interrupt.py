"""Ctrl-C stops a command within 2 s and leaves no partial output or temporary folder
(``benchmarks/ctrl_c.py`` times every command; these are the ones cheap to catch busy)."""

from __future__ import annotations

from pathlib import Path

import pytest

from interrupt_tools import exists, free_port, interrupt, listening

LIBRARY = Path(__file__).resolve().parents[1] / "src" / "semgest" / "library" / "default"
THIRD_PARTY = (".ses", "torchinductor_")  # caches libraries make in $TMPDIR on import


def _ours(leftovers: list[str]) -> list[str]:
    return [p for p in leftovers if not any(part.startswith(THIRD_PARTY)
                                            for part in Path(p).parts)]


def test_ctrl_c_of_library_build_keeps_the_previous_library(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "lib").mkdir()
    (out / "lib" / "inventory.yaml").write_text("gestures: []\n")  # a previous build
    got = interrupt(["library", "build", str(LIBRARY), "-o", str(out / "lib")], wait_s=0.3,
                    ready=exists(out / ".lib.staging-*"), watch=[out], tmp=tmp_path / "tmp")
    assert got.busy and got.returncode == 130, got.stderr[-2000:]
    assert got.stop_s < 2.0
    assert _ours(got.leftovers) == []  # the staging folder is gone
    assert (out / "lib" / "inventory.yaml").read_text() == "gestures: []\n"
    assert "interrupted" in got.stderr


def test_ctrl_c_stops_the_server_at_once(tmp_path):
    pytest.importorskip("uvicorn", reason="semgest serve needs uvicorn (the serve extra)")
    port = free_port()
    got = interrupt(["serve", "--port", str(port), "--results", str(tmp_path / "results")],
                    wait_s=0.3, ready=listening(port), watch=[tmp_path / "results"],
                    tmp=tmp_path / "tmp")
    assert got.busy and got.returncode == 0, got.stderr[-2000:]
    assert got.stop_s < 2.0, got.stderr[-2000:]  # the models were still loading
    assert _ours(got.leftovers) == []
