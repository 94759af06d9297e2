"""Fixtures: tiny untrained models, a 4 s click track with word timings, a fake retriever
(defined in ``tests/fakes/synthesis.py``, shared with the result-editing tests)."""

from fakes.synthesis import model_dir, models, speech

__all__ = ["model_dir", "models", "speech"]
