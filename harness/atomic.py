"""Atomic file output: write under a temporary name in the same directory, then rename.

A reader (or a crash) never sees a half-written file under its final name: the data goes
to ``.<stem>.partial-<pid><suffix>`` next to the target (the suffix is kept, so writers
that pick the format from the extension, like matplotlib, still work), is flushed to
disk, and :func:`os.replace` moves it into place in one step. A writer that raises
leaves no temporary file behind; a process killed hard (SIGKILL) may leave a
``.*.partial-*`` file, which is never mistaken for an output.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

#: Marker in the names of temporary files (``.timeseries.partial-1234.csv``).
PARTIAL_TAG = ".partial-"


def partial_path(path: str | Path) -> Path:
    """The temporary name :func:`atomic_path` writes ``path`` under (same directory)."""
    p = Path(path)
    return p.with_name(f".{p.stem}{PARTIAL_TAG}{os.getpid()}{p.suffix}")


def is_partial(path: str | Path) -> bool:
    """True for a temporary file left by an interrupted :func:`atomic_path`."""
    name = Path(path).name
    return name.startswith(".") and PARTIAL_TAG in name


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class OutputWriteError(OSError):
    """A file could not be written (full disk, quota, I/O error): ``path`` is the file's final
    name (not its temporary one), ``reason`` the operating system's error; ``errno`` and
    ``strerror`` are the reason's."""

    def __init__(self, path: str | Path, reason: OSError) -> None:
        super().__init__(reason.errno, reason.strerror or str(reason))
        self.path = Path(path)
        self.reason = reason

    def __str__(self) -> str:
        return f"could not write {self.path}: {self.strerror}"


@contextmanager
def atomic_path(path: str | Path, *, fsync: bool = True) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path`` atomically.

    Parameters
    ----------
    path : the final file name
    fsync : flush the data to disk before the rename (so a power cut cannot leave an
        empty file under the final name)

    On an exception (``KeyboardInterrupt`` included) the temporary file is removed and
    ``path`` is left as it was; an ``OSError`` of the write (a full disk) is raised as
    :class:`OutputWriteError` naming ``path``.
    """
    final = Path(path)
    tmp = partial_path(final)
    try:
        yield tmp
        if fsync:
            _fsync(tmp)
        os.replace(tmp, final)
    except OutputWriteError:
        tmp.unlink(missing_ok=True)
        raise
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise OutputWriteError(final, e) from e
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)
