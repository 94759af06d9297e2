"""The retrieval task as text (Sec. 5, 5.2): the library prompt, the annotated answer, parsing.

The model sees an instruction listing the library as ``ID LABEL`` lines, the transcript as
the user turn, and answers with the transcript repeated verbatim and ``(ID LABEL)`` right
after each trigger word::

    I am asking you (0213 POINT AT YOU), not anyone else.

Words are ``text.split()``; a placement is (word index, gesture). The answer is built from
*segments* (one per word, one per inserted gesture) so that the token sequence the decoder
enforces and the one fine-tuning teaches are the same.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field

from semgest.errors import SemgestError
from semgest.library.identifiers import assign_semantic_ids

SYSTEM_HEADER = (
    "You annotate speech transcripts with co-speech gestures. Repeat the transcript "
    "exactly, word for word, and insert (ID LABEL) right after a word that a gesture "
    "should accompany. Use only gestures from this list, with their own ID and LABEL. "
    "Most words get no gesture; many sentences get none.\nGestures:\n"
)
TAG = re.compile(r"\(\s*(\d+)\s+([^()]*?)\s*\)")


@dataclass(frozen=True)
class Entry:
    """One gesture as the model sees it: digit identifier ``code`` and ``label``."""

    code: str
    label: str
    gesture_id: str

    @property
    def tag(self) -> str:
        return f"({self.code} {self.label})"


@dataclass
class Catalog:
    """The library as the retrieval model knows it, in listing order."""

    entries: list[Entry]
    name: str = "library"

    def __post_init__(self):
        self.by_code = {e.code: e for e in self.entries}
        self.by_id = {e.gesture_id: e for e in self.entries}
        self.by_label = {e.label.upper(): e for e in self.entries}
        if len(self.by_code) != len(self.entries):
            raise SemgestError("two gestures share an identifier in the catalog")

    def listing(self) -> str:
        return "\n".join(f"{e.code} {e.label}" for e in self.entries)


def catalog_from_library(library, scheme: str = "semantic", seed: int = 0) -> Catalog:
    """A :class:`Catalog` of a loaded library (or inventory); identifiers are assigned
    under ``scheme`` when the gestures carry none (or when the naive ablation is asked)."""
    inventory = getattr(library, "inventory", library)
    if scheme == "naive" or any(g.semantic_id is None for g in inventory.gestures):
        inventory = assign_semantic_ids(inventory, scheme, seed=seed)
    entries = [Entry(g.semantic_id, g.label.upper(), g.id) for g in inventory.gestures]
    entries.sort(key=lambda e: e.code)  # neighbours in the listing share prefixes
    return Catalog(entries, name=getattr(inventory, "name", "library"))


@dataclass(frozen=True)
class Placement:
    """A gesture placed after word ``word_index`` of the transcript."""

    word_index: int
    word: str
    gesture_id: str
    label: str

    def as_json(self) -> dict:
        return {"word_index": self.word_index, "word": self.word,
                "gesture_id": self.gesture_id, "label": self.label}


@dataclass
class Parsed:
    """An answer read back: placements, plus what had to be fixed on the way."""

    placements: list[Placement]
    tags: int = 0  # gesture tags found in the answer
    exact: int = 0  # tags whose identifier and label both exist and belong together
    invalid: int = 0  # tags naming no gesture of the library (dropped)
    repairs: int = 0  # fixes: a wrong label for a valid id, a label without its id, text edits
    notes: list[str] = field(default_factory=list)


# -- prompt --------------------------------------------------------------------------------
def system_prompt(catalog: Catalog) -> str:
    return SYSTEM_HEADER + catalog.listing()


def chatml(role: str, content: str) -> str:
    """One ChatML turn (SmolLM2's and Qwen's chat format)."""
    return f"<|im_start|>{role}\n{content}<|im_end|>\n"


def prompt_prefix(catalog: Catalog, shots: list[tuple[str, str]] = ()) -> str:
    """Everything before the transcript: system turn, few-shot turns, the user header.

    It is the same for every call, so its KV state is computed once and reused."""
    text = chatml("system", system_prompt(catalog))
    for transcript, answer in shots:
        text += chatml("user", transcript) + chatml("assistant", answer)
    return text + "<|im_start|>user\n"


def prompt_middle() -> str:
    """Between the transcript and the answer."""
    return "<|im_end|>\n<|im_start|>assistant\n"


def chat_messages(catalog: Catalog, transcript: str,
                  shots: list[tuple[str, str]] = ()) -> list[dict]:
    """The same prompt as OpenAI-style messages."""
    messages = [{"role": "system", "content": system_prompt(catalog)}]
    for user, answer in shots:
        messages += [{"role": "user", "content": user}, {"role": "assistant", "content": answer}]
    return [*messages, {"role": "user", "content": transcript}]


# -- answer --------------------------------------------------------------------------------
def word_segment(word: str, index: int) -> str:
    return word if index == 0 else " " + word


def gesture_segment(entry: Entry) -> str:
    return " " + entry.tag


def answer_segments(words: list[str], placements: list[tuple[int, str]],
                    catalog: Catalog) -> list[str]:
    """The answer as segments; ``placements`` are (word index, gesture id), one per word."""
    after = {}
    for index, gesture_id in placements:
        after.setdefault(index, gesture_id)
    segments = []
    for i, word in enumerate(words):
        segments.append(word_segment(word, i))
        if i in after:
            segments.append(gesture_segment(catalog.by_id[after[i]]))
    return segments


def format_answer(words: list[str], placements: list[tuple[int, str]], catalog: Catalog) -> str:
    return "".join(answer_segments(words, placements, catalog))


def parse_answer(answer: str, transcript: str, catalog: Catalog) -> Parsed:
    """Read ``(ID LABEL)`` tags back into placements against the transcript's words.

    Tags are resolved by identifier, then by label; the answer's words are aligned to the
    transcript's (difflib), so a model that drops or changes words still places its
    gestures on the right original word. Every fix is counted in ``repairs``.
    """
    words = transcript.split()
    said, tag_after = _split_tags(answer)
    result = Parsed([], tags=sum(len(t) for t in tag_after.values()))
    mapping = _align(said, words)
    if said != words:
        result.repairs += 1
        result.notes.append("answer text differs from the transcript")
    taken = set()
    for said_index, tags in sorted(tag_after.items()):
        for code, label in tags:
            entry = _resolve(code, label, catalog, result)
            if entry is None:
                continue
            index = _nearest_mapped(mapping, said_index, len(words))
            if index is None or index in taken:
                result.repairs += 1
                continue
            taken.add(index)
            result.placements.append(Placement(index, words[index], entry.gesture_id, entry.label))
    result.placements.sort(key=lambda p: p.word_index)
    return result


def _split_tags(answer: str) -> tuple[list[str], dict[int, list[tuple[str, str]]]]:
    """The answer's words without tags, and the tags after each word (index into them)."""
    said: list[str] = []
    tags: dict[int, list[tuple[str, str]]] = {}
    position = 0
    for match in TAG.finditer(answer):
        said += answer[position:match.start()].split()
        if said:  # a tag before any word has nothing to follow
            tags.setdefault(len(said) - 1, []).append((match.group(1), match.group(2)))
        position = match.end()
    said += answer[position:].split()
    return said, tags


def _align(said: list[str], words: list[str]) -> dict[int, int]:
    """Answer word index -> transcript word index, for the words that match."""
    def norm(ws):
        return [re.sub(r"\W", "", w.lower()) for w in ws]

    matcher = difflib.SequenceMatcher(a=norm(said), b=norm(words), autojunk=False)
    mapping = {}
    for op, a1, a2, b1, b2 in matcher.get_opcodes():
        if op in ("equal", "replace"):  # a replaced word stands where the original was
            for k in range(a1, a2):
                mapping[k] = b1 + min(k - a1, b2 - b1 - 1)
    return mapping


def _nearest_mapped(mapping: dict[int, int], said_index: int, n_words: int) -> int | None:
    """The transcript word of the nearest aligned answer word at or before ``said_index``."""
    for k in range(said_index, -1, -1):
        if k in mapping:
            return mapping[k]
    return 0 if n_words else None


def _resolve(code: str, label: str, catalog: Catalog, result: Parsed) -> Entry | None:
    label = " ".join(label.upper().split())
    entry = catalog.by_code.get(code)
    if entry is not None and entry.label == label:
        result.exact += 1
        return entry
    by_label = catalog.by_label.get(label)
    if by_label is not None:  # the label is right, the identifier is not
        result.repairs += 1
        return by_label
    if entry is not None:  # the identifier exists, the label is wrong: trust the identifier
        result.repairs += 1
        return entry
    result.invalid += 1
    result.notes.append(f"no gesture ({code} {label})")
    return None
