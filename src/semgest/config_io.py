"""Model configs as JSON: the dict round trip of config dataclasses, and reading a saved
model folder's ``config.json``. Shared by every stage that saves a model."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, fields, replace
from pathlib import Path
from typing import Any, ClassVar

import torch
from safetensors.torch import load_file, save_file

from semgest.errors import SemgestError
from semgest.io_utils import atomic_path, resolve_inside

CONFIG_FILE = "config.json"
MAX_CONFIG_BYTES = 10_000_000

# Sizes a model config may ask for, checked before any tensor is allocated.
MAX_CONFIG_INT = 65_536  # any one count or width
MAX_MODEL_PARAMETERS = 2_000_000_000  # the paper's generator has ~0.1 billion
_WIDTH_KEYS = ("width", "n_embd", "code_dim", "hidden_size", "d_model")
_DEPTH_KEYS = ("n_layer", "transformer_layers", "res_blocks", "num_layers", "layers")
_TABLE_KEYS = ("codebook_size", "vocab_size", "block_size")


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
        try:
            config = cls(**{k: v for k, v in values.items() if k in known})
        except (TypeError, ValueError, ArithmeticError) as exc:
            raise SemgestError(f"bad {cls.KIND} config ({exc})") from None
        if cls.STRICT:
            check_model_sizes(config.to_dict(), cls.KIND)
        return config


def check_model_sizes(values: dict[str, Any], kind: str = "model",
                      path: str | Path | None = None) -> None:
    """Refuse a model config whose numbers are of the wrong type, not finite, negative or
    too large (:data:`MAX_CONFIG_INT` each, :data:`MAX_MODEL_PARAMETERS` in all, roughly),
    before the network is built: a tampered width would otherwise ask for terabytes."""
    for key, value in values.items():
        if isinstance(value, bool) or value is None or isinstance(value, str | list | dict):
            continue
        if not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
            raise SemgestError(f"{kind} config {key!r} must be a finite number >= 0, "
                               f"got {value!r}", path)
        if isinstance(value, int) and value > MAX_CONFIG_INT:
            raise SemgestError(f"{kind} config {key!r} = {value} is larger than the "
                               f"{MAX_CONFIG_INT} supported", path)
    estimate = estimated_parameters(values)
    if estimate > MAX_MODEL_PARAMETERS:
        raise SemgestError(f"{kind} config describes about {estimate:.3g} parameters, more "
                           f"than the {MAX_MODEL_PARAMETERS:.3g} supported", path)


def estimated_parameters(values: dict[str, Any]) -> float:
    """An upper-bound guess of a network's size from its config: 16 w^2 per layer plus
    the embedding tables, with w the widest width."""
    def number(key: str) -> float:
        value = values.get(key, 0)
        return float(value) if isinstance(value, int | float) and not isinstance(value, bool) \
            else 0.0

    width = max(number(k) for k in _WIDTH_KEYS)
    depth = 1.0 + sum(number(k) for k in _DEPTH_KEYS)
    tables = sum(number(k) for k in _TABLE_KEYS) * max(width, 1.0)
    multiple = max(1.0, number("head_hidden"), number("num_quantizers"), number("codebooks"))
    return 16.0 * width * width * depth * multiple + tables * multiple


def read_model_config(directory: Path, fmt: str, kind: str) -> dict[str, Any]:
    """The parsed ``config.json`` of a saved ``kind`` folder, checked to be ``fmt``."""
    path = Path(directory) / CONFIG_FILE
    if not path.is_file():
        raise SemgestError(f"not a {kind} folder (no {CONFIG_FILE})", directory)
    meta = read_json_file(resolve_inside(directory, CONFIG_FILE, "config"), shown_as=path)
    if not isinstance(meta, dict) or meta.get("format") != fmt:
        raise SemgestError(f"not a {fmt} config", path)
    return meta


def read_json_file(path: Path, max_bytes: int = MAX_CONFIG_BYTES,
                   shown_as: Path | None = None) -> Any:
    """A small JSON file's value; every way it can be bad (missing, unreadable, too large,
    not UTF-8, not JSON, nested too deep) is a :class:`SemgestError` naming it."""
    shown = shown_as or path
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise SemgestError(f"is {size} bytes, more than the {max_bytes} a config may be",
                               shown)
        return json.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise SemgestError(f"not UTF-8 text (byte {exc.start})", shown) from None
    except json.JSONDecodeError as exc:
        raise SemgestError(f"invalid JSON ({exc.msg})", shown, f"line {exc.lineno}") from None
    except RecursionError:
        raise SemgestError("JSON nested too deeply", shown) from None
    except OSError as exc:
        raise SemgestError(f"cannot be read ({exc.strerror or exc})", shown) from None


def load_weights(module, weights: Path) -> None:
    """Load a safetensors state dict into ``module`` (then in eval mode), with clear errors
    for a missing or corrupt file and for weights of another shape."""
    if not weights.is_file():
        raise SemgestError("model weights not found", weights)
    resolve_inside(weights.parent, weights.name, "weights file")
    try:
        state = load_file(str(weights))
    except Exception as exc:  # safetensors raises its own types on corrupt files
        raise SemgestError(f"not a safetensors file ({exc})", weights) from None
    for name, tensor in state.items():
        if tensor.is_floating_point() and not torch.isfinite(tensor).all():
            raise SemgestError(f"tensor {name[:80]!r} holds NaN or infinite values", weights)
    try:
        module.load_state_dict(state)
    except RuntimeError as exc:
        raise SemgestError(f"weights do not match the config ({str(exc)[:300]})",
                           weights) from None
    module.eval()


def preset_with_overrides(presets: dict[str, Any], name: str, kind: str, **train: Any):
    """``presets[name]`` (a model + train pair) with the non-``None`` training overrides."""
    if name not in presets:
        raise SemgestError(f"unknown {kind} preset {name!r}; presets: {', '.join(presets)}")
    preset = presets[name]
    overrides = {k: v for k, v in train.items() if v is not None}
    return type(preset)(preset.model, replace(preset.train, **overrides))


def save_weights(module, weights: Path, fmt: str) -> None:
    """``module``'s state dict as safetensors (contiguous CPU copies), written atomically."""
    tensors = {k: v.detach().cpu().contiguous().clone() for k, v in module.state_dict().items()}
    with atomic_path(weights) as tmp:
        save_file(tensors, str(tmp), metadata={"format": fmt})
