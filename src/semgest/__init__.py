"""semgest: speech to rhythmic and semantic full-body gesture animation.

``from semgest import Synthesizer`` is the Python API (:mod:`semgest.api`); it is imported
on first use, so ``import semgest`` stays light.
"""

from semgest.errors import SemgestError

__version__ = "0.1.0"
__all__ = ["Gesture", "Result", "SemgestError", "SynthOptions", "Synthesizer", "__version__"]
_API = {"Gesture", "Result", "SynthOptions", "Synthesizer"}


def __getattr__(name: str):
    if name in _API:
        from semgest import api

        return getattr(api, name)
    raise AttributeError(f"module 'semgest' has no attribute {name!r}")
