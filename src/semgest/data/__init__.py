"""Dataset readers (SeG, BEAT, BEAT2, ZEGGS, Bandai, any folder) and training windows."""

from semgest.data.clip import Clip
from semgest.data.dataset import Dataset, open_dataset
from semgest.data.readers import READERS, ClipSource, read_seg_inventory
from semgest.data.windows import Window, windows

__all__ = [
    "READERS",
    "Clip",
    "ClipSource",
    "Dataset",
    "Window",
    "open_dataset",
    "read_seg_inventory",
    "windows",
]
