"""Atomic file writing: an output is either complete or absent, never half-written."""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from semgest.errors import SemgestError

STAGING_MARK = ".staging-"  # .OUT.staging-<pid>-<random>: a folder being written
OLD_MARK = ".old-"  # .OUT.old-<pid>-<random>: the previous result, until the swap is done


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=".part" + path.suffix, dir=path.parent
    )
    os.close(fd)
    tmp_path = Path(tmp)
    # mkstemp makes the file owner-only; an output should get the usual umask permissions.
    os.chmod(tmp_path, 0o666 & ~_current_umask())
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def resolve_inside(root: str | Path, name: str | Path, what: str = "file") -> Path:
    """``root / name`` resolved (symlinks followed), refused unless it stays inside ``root``.

    For files that an untrusted folder (a library, a result, a model) names: an absolute
    path, a ``..`` climb or a symlink out of the folder is an error that names the entry
    but never reads or echoes the file it points to."""
    root = Path(root)
    text = str(name)
    if not text or "\x00" in text:
        raise SemgestError(f"{what} has an empty or invalid name", root)
    base = root.resolve()
    try:
        target = (base / name).resolve()
    except (OSError, RuntimeError):  # a symlink loop
        raise SemgestError(f"{what} {text[:80]!r} cannot be resolved", root) from None
    if target != base and base not in target.parents:
        raise SemgestError(f"{what} {text[:80]!r} lies outside the folder; only files "
                           "inside it are read", root)
    return target


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="")


# -- result folders: replaced whole, the previous one never lost -------------------------------
@contextlib.contextmanager
def staged_folder(out_dir: str | Path) -> Iterator[Path]:
    """A hidden folder beside ``out_dir`` to write into; on success it replaces ``out_dir``
    (:func:`replace_folder`), on any failure or interrupt it is removed and ``out_dir`` is
    untouched. Staging folders that killed runs left behind are cleaned up first."""
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    if out_dir.exists() and not out_dir.is_dir():
        raise SemgestError("output path exists and is not a folder", out_dir)
    recover_folder(out_dir)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}{STAGING_MARK}{os.getpid()}-",
                                dir=out_dir.parent))
    try:
        yield tmp
        tmp.chmod(0o777 & ~_current_umask())
        replace_folder(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def replace_folder(new: Path, out_dir: Path) -> None:
    """Put folder ``new`` at ``out_dir`` so that at every instant one complete result is
    there or recoverable: an atomic exchange where the kernel offers one (Linux
    ``renameat2``), else the old folder is first renamed aside and :func:`recover_folder`
    puts it back if the process dies before the new one is in place."""
    if not out_dir.exists():
        os.rename(new, out_dir)
        return
    if _exchange(new, out_dir):
        shutil.rmtree(new, ignore_errors=True)  # now holds the previous result
        return
    old = out_dir.with_name(f".{out_dir.name}{OLD_MARK}{new.name.rsplit('-', 1)[-1]}")
    os.rename(out_dir, old)
    os.rename(new, out_dir)
    shutil.rmtree(old, ignore_errors=True)


def recover_folder(out_dir: str | Path) -> None:
    """Undo what a killed run left beside ``out_dir``: a previous result renamed aside
    goes back when ``out_dir`` is missing (else it is deleted), and staging folders of
    processes no longer running are deleted."""
    out_dir = Path(out_dir)
    if not out_dir.parent.is_dir():
        return
    for old in sorted(out_dir.parent.glob(f".{out_dir.name}{OLD_MARK}*")):
        if not out_dir.exists():
            os.rename(old, out_dir)
        else:
            shutil.rmtree(old, ignore_errors=True)
    for staging in out_dir.parent.glob(f".{out_dir.name}{STAGING_MARK}*"):
        pid = staging.name.removeprefix(f".{out_dir.name}{STAGING_MARK}").split("-")[0]
        if pid.isdigit() and not _process_alive(int(pid)):
            shutil.rmtree(staging, ignore_errors=True)


def _process_alive(pid: int) -> bool:
    if pid == os.getpid():
        return False  # this process has no staging folder open yet
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2); False where that is unavailable."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.EXDEV):
        return False
    raise OSError(code, os.strerror(code), str(b))
