"""Dataset readers (SeG, BEAT, BEAT2, ZEGGS, Bandai, any folder) and training windows."""

from semgest.data.clip import Clip, Word
from semgest.data.dataset import Dataset, open_dataset
from semgest.data.readers import READERS, ClipSource, read_seg_inventory
from semgest.data.windows import Window, windows
from semgest.data.words import read_words

__all__ = [
    "READERS",
    "Clip",
    "ClipSource",
    "Dataset",
    "Window",
    "Word",
    "open_dataset",
    "read_seg_inventory",
    "read_words",
    "windows",
]
