"""``semgest edit``: apply the edits, rewrite the folder, say what changed."""

from __future__ import annotations

from pathlib import Path

from semgest.commands.synth import summary
from semgest.edit.result import Edit, edit_result


def edit_command(folder: str | Path, edits: list[Edit], **options) -> str:
    """The edits applied, then the synthesis summary of the rewritten folder; ``options``
    go to :func:`semgest.edit.result.edit_result`."""
    edited, out_dir, timings = edit_result(folder, edits, **options)
    return "\n".join([f"edited: {'; '.join(e.describe() for e in edits)}",
                      summary(edited, out_dir, timings)])
