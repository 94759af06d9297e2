"""The options of one synthesis: ablation switches, sampling, retriever and post-processing."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from semgest.merge import BEAT_SEARCH_S, RAMP_SECONDS

# Former field names, still read where saved options come back (a result folder's timeline,
# the Python API's keyword changes).
RENAMED_FIELDS = {"density_bias": "density"}


@dataclass
class SynthOptions:
    semantic: bool = True  # False: the paper's "w/o semantic alignment" ablation
    beat_snap: bool = True  # False: merge at the trigger word's midpoint
    blend: bool = True  # False: hard replacement, no weighted ramps
    # The gesturing hands' fingers from the library clip rather than from the decoded
    # stroke tokens (which can round three raised fingers to one); False: the paper's path.
    hand_shapes: bool = True
    # The gesturing arms too (where the hands go); False: the decoded stroke's arms.
    library_arms: bool = True
    # Audio without a transcript or text is transcribed offline (the asr extra); False:
    # rhythmic gestures only.
    asr: bool = True
    seed: int = 0
    top_k: int = 5
    temperature: float = 1.0
    retriever: str = "local"  # local | embedding | openai
    retriever_url: str | None = None  # the openai backend's endpoint and model name
    retriever_model: str | None = None
    retriever_mode: str = "finetuned"  # finetuned (with an adapter) | few | zero
    id_scheme: str = "semantic"  # semantic | naive (zero/few-shot; an adapter has its own)
    # A LoRA adapter folder used instead of the model folder's (e.g. one trained with
    # ``--scheme naive`` for the paper's naive-indexer ablation).
    retriever_adapter: str | None = None
    density: float = 0.0  # > 0 opens more gestures (local backend)
    ramp_seconds: float = RAMP_SECONDS
    search_seconds: float = BEAT_SEARCH_S
    # Gaussian low-pass of the decoded motion (2 frames at 60 fps): the decoder upsamples
    # each token to 4 frames and leaves jerk at the frame rate; 0 turns it off.
    smooth_seconds: float = 0.033

    def as_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, saved: dict[str, Any]) -> SynthOptions:
        """Options as :meth:`as_json` wrote them, former names read as the current ones and
        unknown keys left out."""
        return cls(**{k: v for k, v in renamed_fields(saved).items()
                      if k in cls.__dataclass_fields__})


def renamed_fields(options: dict[str, Any]) -> dict[str, Any]:
    """``options`` with former field names replaced by the current ones."""
    return {RENAMED_FIELDS.get(k, k): v for k, v in options.items()}
