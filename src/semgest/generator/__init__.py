"""Gesture generator (Sec. 4.2): an audio-conditioned causal GPT over motion tokens.

    gen = GestureGenerator.from_pretrained("runs/generator-demo")
    feats = audio_features("speech.wav", gen.config.token_rate)   # [L, 48]
    tokens = gen.generate(feats, top_k=5, seed=0)                  # Tokens, L steps
    motion = GestureTokenizer.from_pretrained(gen.tokenizer_dir).decode(tokens)

Training: :func:`semgest.generator.train.train_generator`; evaluation (token accuracy and
perplexity per level): :func:`semgest.generator.evaluate.evaluate_generator`.
"""

from semgest.generator.config import (
    PRESETS,
    GeneratorConfig,
    GeneratorPreset,
    GeneratorTrainConfig,
    get_preset,
)
from semgest.generator.generator import GestureGenerator

__all__ = ["PRESETS", "GeneratorConfig", "GeneratorPreset", "GeneratorTrainConfig",
           "GestureGenerator", "get_preset"]
