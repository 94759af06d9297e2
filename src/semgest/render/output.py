"""Writing outputs: atomically, with a clear error when the place cannot be written."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from PIL import Image

from semgest.errors import SemgestError
from semgest.io_utils import atomic_path


@contextlib.contextmanager
def output_file(path: str | Path) -> Iterator[Path]:
    """``atomic_path`` whose failure to even start (no permission, a file in the way of the
    folder, the path is a folder) is reported as a :class:`SemgestError` naming ``path``."""
    path = Path(path)
    if path.is_dir():
        raise SemgestError("is a folder, expected a file name", path)
    with contextlib.ExitStack() as stack:
        try:
            tmp = stack.enter_context(atomic_path(path))
        except OSError as exc:
            raise SemgestError(f"cannot write here: {exc.strerror or exc}", path) from None
        yield tmp


def save_png(image: Image.Image, path: str | Path) -> Path:
    with output_file(path) as tmp:
        image.save(tmp, format="PNG")
    return Path(path)


def check_writable_folder(folder: str | Path) -> Path:
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SemgestError(f"cannot create the folder: {exc.strerror or exc}", folder) from None
    if not os.access(folder, os.W_OK):
        raise SemgestError("the folder is not writable", folder)
    return folder
