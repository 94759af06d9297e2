"""The words of the test speech and a retriever that places one gesture."""

from __future__ import annotations

from semgest.retrieval.retriever import Retrieved
from semgest.retrieval.task import Placement

WORDS = ["so", "this", "is", "a", "great", "idea", "and", "three", "reasons", "why"]


class FakeRetriever:
    """Places thumbs_up after "great" (index 4 of any sentence that has it)."""

    def retrieve(self, text: str) -> Retrieved:
        said = text.split()
        found = [Placement(i, w, "thumbs_up", "THUMBS UP") for i, w in enumerate(said)
                 if w == "great"]
        return Retrieved(found, text)
