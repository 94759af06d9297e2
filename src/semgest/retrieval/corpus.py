"""Instruction data: the annotated corpus and sentences built from a library's examples.

``data/corpus.jsonl`` holds our own annotated talk-like sentences for the default library,
one JSON object a line: ``{"id", "split", "genre", "text", "gestures": [{"word_index",
"word", "id"}]}``. Any library also yields data from its own example sentences (Sec. 5.2):
each example gets its gesture at the word most similar (MiniLM) to the gesture's label and
meaning. For the default library those go to training only; a library without a corpus
(an imported SeG) is split by sentence into train/dev/test by a hash of the text, so the
split is fixed whatever the order.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from semgest.errors import SemgestError
from semgest.library.embedding import embed_texts, gesture_text
from semgest.library.seg_import import read_seg

CORPUS_PATH = Path(__file__).parent / "data" / "corpus.jsonl"
SPLITS = ("train", "dev", "test")
_STOPWORD_TEXT = """
    a an the and or but so of to in on at by for with from as is are was were be been am
    i you he she it we they me him her us them my your his its our their this that these
    those there here not no do does did have has had will would can could should just very
    what which who whom when where why how if then than too also all any some one
"""
STOPWORDS = frozenset(_STOPWORD_TEXT.split())


@dataclass
class Example:
    """One annotated sentence; ``gestures`` are (word index, gesture id)."""

    id: str
    split: str
    text: str
    gestures: list[tuple[int, str]]
    genre: str = "talk"

    @property
    def words(self) -> list[str]:
        return self.text.split()


def load_corpus(path: str | Path | None = None, gesture_ids: set[str] | None = None
                ) -> list[Example]:
    """The annotated corpus; with ``gesture_ids``, gestures outside it are an error."""
    path = Path(path) if path is not None else CORPUS_PATH
    if not path.is_file():
        raise SemgestError("no annotated corpus here", path)
    examples = []
    for line_no, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.strip():
            examples.append(_parse_line(line, path, line_no, gesture_ids))
    return examples


def _parse_line(line: str, path: Path, line_no: int, gesture_ids: set[str] | None) -> Example:
    try:
        row = json.loads(line)
        words = row["text"].split()
        gestures = [(int(g["word_index"]), str(g["id"])) for g in row.get("gestures", [])]
        example = Example(str(row["id"]), row["split"], row["text"], gestures,
                          row.get("genre", "talk"))
    except (ValueError, KeyError, TypeError) as err:
        raise SemgestError(f"not a corpus row ({err})", path, f"line {line_no}") from err
    if example.split not in SPLITS:
        raise SemgestError(f"split {example.split!r} is none of {SPLITS}", path, f"line {line_no}")
    for index, gesture_id in gestures:
        if not 0 <= index < len(words):
            raise SemgestError(f"word_index {index} outside the sentence", path, f"line {line_no}")
        if gesture_ids is not None and gesture_id not in gesture_ids:
            raise SemgestError(f"unknown gesture {gesture_id!r}", path, f"line {line_no}")
    return example


def hashed_split(text: str, dev: float = 0.1, test: float = 0.15) -> str:
    """A fixed split for a sentence, from its text alone."""
    u = int(hashlib.sha256(text.strip().lower().encode()).hexdigest()[:8], 16) / 0xFFFFFFFF
    return "test" if u < test else "dev" if u < test + dev else "train"


def library_examples(gestures, split: str | None = "train") -> list[Example]:
    """One example per example sentence of each gesture, its gesture at the trigger word.

    ``split=None`` assigns :func:`hashed_split` instead of one split for all."""
    examples = []
    for g in gestures:
        for k, sentence in enumerate(g.examples):
            if sentence.split():
                examples.append(Example(f"lib-{g.id}-{k}", split or hashed_split(sentence),
                                        sentence, [], genre="library"))
    owners = [g for g in gestures for s in g.examples if s.split()]
    for example, g, index in zip(examples, owners, _trigger_words(examples, owners), strict=True):
        example.gestures = [(index, g.id)]
    return examples


def _trigger_words(examples: list[Example], gestures) -> list[int]:
    """The content word of each sentence nearest in meaning to its gesture."""
    candidates = [_content_words(e.words) for e in examples]
    vocab = sorted({_bare(e.words[i]) for e, c in zip(examples, candidates, strict=True)
                    for i in c})
    word_vectors = dict(zip(vocab, embed_texts(vocab), strict=True))
    targets = embed_texts([gesture_text(g.label, g.description, g.meaning) for g in gestures])
    chosen = []
    for example, cands, target in zip(examples, candidates, targets, strict=True):
        scores = [float(word_vectors[_bare(example.words[i])] @ target) for i in cands]
        chosen.append(cands[int(np.argmax(scores))])
    return chosen


def _bare(word: str) -> str:
    return re.sub(r"[^\w'-]", "", word.lower()) or word.lower()


def _content_words(words: list[str]) -> list[int]:
    content = [i for i, w in enumerate(words) if _bare(w) not in STOPWORDS]
    return content or list(range(len(words)))


def examples_for(library, split: str, corpus_path: str | Path | None = None) -> list[Example]:
    """The data of ``split`` for a library: its corpus if one fits, else its examples.

    The default library's corpus covers its gestures; the library's own example sentences
    join the training split (never dev or test)."""
    gestures = getattr(library, "gestures", None) or library.inventory.gestures
    ids = {g.id for g in gestures}
    corpus = _fitting_corpus(corpus_path, ids)
    if corpus is None:
        return [e for e in library_examples(gestures, split=None) if e.split == split]
    chosen = [e for e in corpus if e.split == split]
    if split == "train":
        chosen += library_examples(gestures, split="train")
    return chosen


def _fitting_corpus(path: str | Path | None, ids: set[str]) -> list[Example] | None:
    path = Path(path) if path is not None else CORPUS_PATH
    if not path.is_file():
        return None
    corpus = load_corpus(path)
    used = {gid for e in corpus for _, gid in e.gestures}
    if not used or not used <= ids:
        return None  # the corpus belongs to another library
    return corpus


def seg_library(seg_dir: str | Path | None = None):
    """The imported SeG inventory (``../shared/data/seg`` by default), clips unchecked."""
    if seg_dir is None:
        shared = Path(os.environ.get("SEMGEST_SHARED_DATA",
                                     Path(__file__).resolve().parents[4] / "shared" / "data"))
        seg_dir = shared / "seg"
    return read_seg(seg_dir, strokes=False).inventory
