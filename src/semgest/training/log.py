"""The JSONL training log: one record per line, each with its ``step``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from semgest.io_utils import write_text_atomic

LOG_FILE = "train_log.jsonl"


def append_jsonl(path: Path, record: dict[str, Any]) -> None:
    with path.open("a", encoding="utf-8") as f:
        f.write(json.dumps(record) + "\n")


def read_log(path: Path) -> list[dict[str, Any]]:
    """The log's records; a line cut short by a kill is skipped."""
    if not path.is_file():
        return []
    records = []
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(record, dict):
            records.append(record)
    return records


def truncate_log(path: Path, step: int) -> None:
    """Keep the records up to ``step`` (a resumed run redoes the steps after its checkpoint;
    0: a new run), so that no step appears twice."""
    if not path.is_file():
        return
    kept = [r for r in read_log(path) if isinstance(r.get("step"), int) and r["step"] <= step]
    write_text_atomic(path, "".join(json.dumps(r) + "\n" for r in kept))
