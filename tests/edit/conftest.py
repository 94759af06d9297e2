"""Fixtures for the editing tests: tiny untrained models and speech (the synthesis fixtures)."""

from __future__ import annotations

from fakes.synthesis import model_dir, models, speech

__all__ = ["model_dir", "models", "speech"]
