"""semgest: speech to rhythmic and semantic full-body gesture animation."""

from semgest.errors import SemgestError

__version__ = "0.1.0"
__all__ = ["SemgestError", "__version__"]
