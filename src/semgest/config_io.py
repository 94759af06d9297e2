"""Model configs as JSON: the dict round trip of config dataclasses, and reading a saved
model folder's ``config.json``. Shared by every stage that saves a model."""

from __future__ import annotations

import json
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any, ClassVar

from semgest.errors import SemgestError

CONFIG_FILE = "config.json"


class DictConfig:
    """Mixin for config dataclasses: ``to_dict`` and ``from_dict``.

    A model config (``STRICT``) refuses keys it does not know, since they would change the
    network silently; a training config ignores them, so old checkpoints still resume.
    """

    KIND: ClassVar[str] = "model"
    STRICT: ClassVar[bool] = True

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]):
        known = {f.name for f in fields(cls)}
        unknown = set(values) - known
        if unknown and cls.STRICT:
            raise SemgestError(f"unknown {cls.KIND} config keys: {', '.join(sorted(unknown))}")
        return cls(**{k: v for k, v in values.items() if k in known})


def read_model_config(directory: Path, fmt: str, kind: str) -> dict[str, Any]:
    """The parsed ``config.json`` of a saved ``kind`` folder, checked to be ``fmt``."""
    path = directory / CONFIG_FILE
    if not path.is_file():
        raise SemgestError(f"not a {kind} folder (no {CONFIG_FILE})", directory)
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise SemgestError(f"invalid JSON ({exc.msg})", path, f"line {exc.lineno}") from None
    if not isinstance(meta, dict) or meta.get("format") != fmt:
        raise SemgestError(f"not a {fmt} config", path)
    return meta


def load_weights(module, weights: Path) -> None:
    """Load a safetensors state dict into ``module`` (then in eval mode), with clear errors
    for a missing or corrupt file and for weights of another shape."""
    from safetensors.torch import load_file

    if not weights.is_file():
        raise SemgestError("model weights not found", weights)
    try:
        state = load_file(str(weights))
    except Exception as exc:  # safetensors raises its own types on corrupt files
        raise SemgestError(f"not a safetensors file ({exc})", weights) from None
    try:
        module.load_state_dict(state)
    except RuntimeError as exc:
        raise SemgestError(f"weights do not match the config ({exc})", weights) from None
    module.eval()


def preset_with_overrides(presets: dict[str, Any], name: str, kind: str, **train: Any):
    """``presets[name]`` (a model + train pair) with the non-``None`` training overrides."""
    from dataclasses import replace

    if name not in presets:
        raise SemgestError(f"unknown {kind} preset {name!r}; presets: {', '.join(presets)}")
    preset = presets[name]
    overrides = {k: v for k, v in train.items() if v is not None}
    return type(preset)(preset.model, replace(preset.train, **overrides))


def save_weights(module, weights: Path, fmt: str) -> None:
    """``module``'s state dict as safetensors (contiguous CPU copies), written atomically."""
    from safetensors.torch import save_file

    from semgest.io_utils import atomic_path

    tensors = {k: v.detach().cpu().contiguous().clone() for k, v in module.state_dict().items()}
    with atomic_path(weights) as tmp:
        save_file(tensors, str(tmp), metadata={"format": fmt})
