"""The gesture inventory: one human-editable YAML/JSON file per library folder.

A library folder holds ``inventory.yaml`` (or ``.json``) and the motion it points to::

    name: semgest-default
    fps: 60
    gestures:
      - id: point_you                  # stable identifier: lower case, digits, _ and -
        label: POINT AT YOU            # unique, what the retrieval model writes
        description: ...               # what the body does
        meaning: ...                   # what it means in context
        examples: [..., ..., ...]      # sentences where it fits
        source: ...                    # who made the motion, licence, credit
        official_id: null              # SeG's own index when imported from SeG
        semantic_id: null              # our semantics-aware identifier, once assigned
        hands: right                   # left | right | both: who carries the gesture
        clips:
          - {name: right, authored: motions/pointing.yaml#point_you}
          - {name: left, authored: motions/pointing.yaml#point_you, mirror: true}
          - {name: seg-1, bvh: /data/seg/bvh/FOREFINGER_POINT-1.bvh, stroke: [0.8, 1.8]}

A clip is either a BVH file (relative to the folder, or absolute for an imported copy kept
elsewhere) or an authored keyframe clip (``file#name``) with a variation (mirror, tempo,
amplitude). ``stroke`` is (start, end) seconds; authored clips know it from their phases.
Every problem found on loading is reported at once, naming the gesture and the field.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from semgest.errors import SemgestError
from semgest.io_utils import write_text_atomic

Hands = Literal["left", "right", "both"]
INVENTORY_NAMES = ("inventory.yaml", "inventory.yml", "inventory.json")
ID_PATTERN = r"^[a-z0-9][a-z0-9_\-]*$"


class LibraryError(SemgestError):
    """A library that cannot be used; ``problems`` lists every problem found."""

    def __init__(self, problems: list[str], path: str | Path | None = None):
        self.problems = list(problems)
        count = f"{len(problems)} problem{'s' if len(problems) != 1 else ''}"
        super().__init__(f"{count} in the gesture library:\n  - " + "\n  - ".join(problems),
                         path)


class Clip(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str | None = None
    bvh: str | None = None
    authored: str | None = None  # "file.yaml#clip" relative to the library folder
    mirror: bool = False
    tempo: float = Field(1.0, gt=0.25, le=4.0)
    amplitude: float = Field(1.0, gt=0.1, le=2.0)
    stroke: tuple[float, float] | None = None
    hands: Hands | None = None

    @model_validator(mode="after")
    def _one_source(self):
        if (self.bvh is None) == (self.authored is None):
            raise ValueError("a clip needs exactly one of 'bvh' or 'authored'")
        varied = self.mirror or self.tempo != 1.0 or self.amplitude != 1.0
        if self.bvh is not None and varied:
            raise ValueError("mirror, tempo and amplitude apply to authored clips only")
        if self.stroke is not None and not 0 <= self.stroke[0] < self.stroke[1]:
            raise ValueError(f"stroke {list(self.stroke)} must be 0 <= start < end seconds")
        return self


class Gesture(BaseModel):
    model_config = ConfigDict(extra="forbid")
    id: str = Field(pattern=ID_PATTERN, max_length=64)
    label: str = Field(min_length=1, max_length=80)
    description: str = Field(min_length=1)
    meaning: str = Field(min_length=1)
    examples: list[str] = Field(min_length=1)
    source: str = Field(min_length=1)
    official_id: str | None = None
    semantic_id: str | None = None
    category: str | None = None
    hands: Hands = "both"
    clips: list[Clip] = Field(min_length=1)

    def clip_names(self) -> list[str]:
        return [c.name or str(k) for k, c in enumerate(self.clips)]


class Inventory(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = "library"
    description: str = ""
    version: int = 1
    fps: float = Field(60.0, gt=0)
    gestures: list[Gesture]


# -- reading --------------------------------------------------------------------------------
def inventory_file(path: str | Path) -> Path:
    """The inventory file of a library folder (or the file itself)."""
    path = Path(path)
    if path.is_file():
        return path
    for name in INVENTORY_NAMES:
        if (path / name).is_file():
            return path / name
    if not path.exists():
        raise SemgestError("no such library folder or file", path)
    raise SemgestError(f"no inventory here (looked for {', '.join(INVENTORY_NAMES)})", path)


MAX_DOCUMENT_BYTES = 20_000_000
MAX_NESTING = 100  # an inventory nests 4 deep; libyaml's C parser crashes past ~50,000
_BRACKETS = re.compile(r"[^\[\]{}]+")


def read_text_document(path: Path) -> str:
    """A library file's text; missing, unreadable, too large or not UTF-8 is a
    :class:`SemgestError` that names the file (and never shows its bytes)."""
    try:
        size = path.stat().st_size
        if size > MAX_DOCUMENT_BYTES:
            raise SemgestError(f"is {size} bytes, more than the {MAX_DOCUMENT_BYTES} a library "
                               "file may be", path)
        data = path.read_bytes()
    except OSError as exc:
        raise SemgestError(f"cannot be read ({exc.strerror or exc})", path) from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise SemgestError(f"not UTF-8 text (byte {exc.start})", path, f"line {line}") from None


def read_document(path: Path) -> Any:
    """Parsed YAML or JSON; a syntax error names the file and the line."""
    text = read_text_document(path)
    if _flow_depth(text) > MAX_NESTING:
        raise SemgestError(f"nested more than {MAX_NESTING} deep", path)
    try:
        if path.suffix == ".json":
            return json.loads(text)
        # libyaml's safe loader when PyYAML has it: the same documents, faster.
        return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except json.JSONDecodeError as exc:
        raise SemgestError(f"not valid JSON: {exc.msg}", path, f"line {exc.lineno}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else None
        raise SemgestError(f"not valid YAML: {getattr(exc, 'problem', exc)}", path,
                           where) from None
    except RecursionError:
        raise SemgestError("nested too deeply", path) from None


def _flow_depth(text: str) -> int:
    """The deepest nesting of ``[``/``{`` (quoted text counted too: an upper bound)."""
    depth = deepest = 0
    for ch in _BRACKETS.sub("", text):
        depth = max(0, depth + (1 if ch in "[{" else -1))
        deepest = max(deepest, depth)
    return deepest


def parse_inventory(data: Any, path: str | Path | None = None) -> Inventory:
    """Schema-validate a parsed inventory; all problems at once, by gesture and field."""
    if not isinstance(data, dict):
        raise LibraryError(["the inventory must be a mapping with a 'gestures' list"], path)
    try:
        return Inventory.model_validate(data)
    except ValidationError as exc:
        raise LibraryError([_describe(err, data) for err in exc.errors()], path) from None


def _describe(err: dict, data: dict) -> str:
    loc = list(err["loc"])
    message = err["msg"].removeprefix("Value error, ")
    if len(loc) >= 2 and loc[0] == "gestures" and isinstance(loc[1], int):
        field = _field_path(loc[2:]) or "(the entry itself)"
        return f"{gesture_name(data, loc[1])}, field {field}: {message}"
    return f"field {_field_path(loc)}: {message}"


def gesture_name(data: dict, index: int) -> str:
    """``gesture 'point_you' (#3)``, or just the position when it has no usable id."""
    gestures = data.get("gestures")
    entry = gestures[index] if isinstance(gestures, list) and index < len(gestures) else None
    ident = entry.get("id") if isinstance(entry, dict) else None
    if isinstance(ident, str):
        return f"gesture {ident!r} (#{index + 1})"
    return f"gesture #{index + 1}"


def _field_path(loc: list) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("function-after",) or str(part).startswith(("function-", "tuple[")):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


def duplicate_problems(inventory: Inventory) -> list[str]:
    """Identifiers and labels must be unique (labels compared ignoring case and spaces)."""
    problems = []
    for what, key in (("identifier", lambda g: g.id),
                      ("label", lambda g: " ".join(g.label.upper().split()))):
        seen: dict[str, int] = {}
        for k, g in enumerate(inventory.gestures):
            value = key(g)
            if value in seen:
                problems.append(f"gesture {g.id!r} (#{k + 1}), field "
                                f"{'id' if what == 'identifier' else 'label'}: duplicate {what} "
                                f"{value!r}, also used by gesture #{seen[value] + 1}")
            else:
                seen[value] = k
    return problems


def save_inventory(inventory: Inventory, path: str | Path) -> Path:
    """Write an inventory as YAML (or JSON by suffix), atomically, without empty fields."""
    data = inventory.model_dump(mode="json", exclude_defaults=True)
    data["gestures"] = [
        {**g, "clips": [{k: v for k, v in c.items() if v is not None} for c in g["clips"]]}
        for g in data["gestures"]
    ]
    path = Path(path)
    if path.suffix == ".json":
        text = json.dumps(data, indent=2, ensure_ascii=False) + "\n"
    else:
        text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=100)
    write_text_atomic(path, text)
    return path
