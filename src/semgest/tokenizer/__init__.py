"""Gesture tokenizer (Sec. 4.1): body and hand residual VQ-VAEs.

    tok = GestureTokenizer.from_pretrained("runs/tokenizer-demo")
    tokens = tok.encode(motion)          # Tokens: body, hands [R, L] int codes
    motion2 = tok.decode(tokens)         # Motion at the model's fps, same length
    latents = tok.latents(tokens)        # {"body": [L, C], "hands": [L, C]} summed codes
    motion3 = tok.decode_latents(latents, tokens.num_frames, tokens.origin)

Training: :func:`semgest.tokenizer.train.train_tokenizer`; evaluation:
:func:`semgest.tokenizer.evaluate.evaluate_tokenizer`.
"""

from semgest.tokenizer.config import PRESETS, TokenizerConfig, TrainConfig, get_preset
from semgest.tokenizer.tokenizer import GestureTokenizer, Tokens

__all__ = ["PRESETS", "GestureTokenizer", "TokenizerConfig", "Tokens", "TrainConfig", "get_preset"]
