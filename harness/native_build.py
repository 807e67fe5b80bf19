"""Compile C sources into a shared library once, cached on disk by a hash of sources and
flags, and load it: the one loader of the harness's C.

The harness compiles one kind of C at run time, optionally (it falls back to the
interpreted path, with one warning per process, when no compiler works): the NMPC's RTI
step (:mod:`controllers.guidance.nmpc.solver`, ``guidance.nmpc.codegen``), CasADi-generated
C plus the hand-written driver ``controllers/guidance/nmpc/rti_driver.c``.

(The autopilot and the sensors and estimators are compiled by numba from their one Python
definition, :mod:`controllers.autopilot.autopilot` and :mod:`harness.jit`, with no C
compiler.)

Hand-written C lives in ``.c`` files shipped as package data (:func:`package_source`);
``tests/test_c_sources.py`` compiles every one with ``-Wall -Wextra -Werror``.

The compiler is ``$CC``, a command as ``make`` reads it (default ``gcc``; ``CC="ccache
gcc"`` works). Libraries go to ``$FW_NMPC_CACHE_DIR`` or ``~/.cache/fw-nmpc-harness``, named
``<name>_<hash>.so``; a library is written under a temporary name (of the process and
thread) and renamed into place, so concurrent builders (campaign workers, a Dask worker's
threads) never load a half-written file; a cached library cut
short (shorter than its ELF headers say) is compiled again rather than loaded.

Pruning: loading a cached library marks it used (its modification time); whenever a
library is compiled, cached libraries no source has asked for in :data:`PRUNE_AFTER_S`
(those of earlier sources, of other horizons or settings no longer flown) and temporary
files left by killed builders are removed. A library in use is never older than that, so
concurrent processes and checkouts sharing the cache keep what they load.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import importlib.resources
import logging
import os
import shlex
import shutil
import struct
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

log = logging.getLogger(__name__)

CACHE_ENV: str = "FW_NMPC_CACHE_DIR"
"""Environment variable naming the cache directory of compiled libraries."""
DEFAULT_CACHE_DIR: Path = Path.home() / ".cache" / "fw-nmpc-harness"
"""Cache directory when :data:`CACHE_ENV` is unset."""
CFLAGS: tuple[str, ...] = ("-O3", "-fPIC", "-shared")
"""Compiler flags of every library (before the caller's own)."""

PRUNE_AFTER_S: float = 30 * 86400.0
"""A cached library not loaded for this long (s) is removed when another is compiled."""

Sources = str | bytes | Mapping[str, bytes]
"""One C translation unit (text or bytes), or files by name (``.c`` files compiled and linked together,
headers found beside them)."""

_WARNED_NO_COMPILER: set[tuple[str, str]] = set()
"""(what, compiler) pairs already reported missing: the warning is logged once per process."""


def cache_dir() -> Path:
    """Directory of compiled libraries: ``$FW_NMPC_CACHE_DIR`` or ``~/.cache/fw-nmpc-harness``."""
    env = os.environ.get(CACHE_ENV)
    return Path(env).expanduser() if env else DEFAULT_CACHE_DIR


def _compiler_command() -> tuple[str, list[str] | None]:
    """``$CC`` as given (default ``gcc``), and as a command: the compiler's path, then the
    words that follow it (``CC="ccache gcc"``, ``CC="gcc -m64"``, as ``make`` reads it);
    None when the first word is not on the PATH."""
    given = os.environ.get("CC", "gcc")
    try:
        words = shlex.split(given)
    except ValueError:  # unbalanced quotes: no command
        words = []
    path = shutil.which(words[0]) if words else None
    return given, [path, *words[1:]] if path else None


def compiler() -> str | None:
    """Path of the C compiler (the first word of ``$CC``, default ``gcc``), or None when it
    is not on the PATH."""
    command = _compiler_command()[1]
    return command[0] if command else None


def no_compiler(what: str, fallback: str) -> bool:
    """True, after the warning (once per process for ``what`` and ``$CC``), when there is no
    C compiler: a caller can skip preparing source it cannot compile."""
    cc_name, cc = _compiler_command()
    if cc is not None:
        return False
    if (what, cc_name) not in _WARNED_NO_COMPILER:  # a campaign builds many solvers
        _WARNED_NO_COMPILER.add((what, cc_name))
        log.warning("%s: no C compiler found (CC=%s); %s", what, cc_name, fallback)
    return True


def package_source(package: str, filename: str) -> bytes:
    """A C source shipped as package data: ``filename`` beside the modules of ``package``
    (e.g. ``package_source("controllers.guidance.nmpc", "rti_driver.c")``), as bytes."""
    return (importlib.resources.files(package) / filename).read_bytes()


def _files(source: Sources, name: str) -> dict[str, bytes]:
    if isinstance(source, str):
        source = source.encode()
    return {f"{name}.c": source} if isinstance(source, bytes) else dict(source)


def library_path(source: Sources, name: str, *, flags: Sequence[str] = (), salt: str = "",
                 directory: Path | None = None) -> Path:
    """Where the library of ``source`` (see :func:`compile_library`) is cached: ``<name>_<hash>.so``,
    the hash over every file's name and text, the flags and ``salt``."""
    h = hashlib.sha256()
    for fname, text in sorted(_files(source, name).items()):
        h.update(fname.encode() + b"\0" + text + b"\0")
    h.update((" ".join((*CFLAGS, *flags)) + salt).encode())
    directory = Path(directory) if directory is not None else cache_dir()
    return directory / f"{name}_{h.hexdigest()[:16]}.so"


def compile_library(source: Sources, name: str, *, what: str, fallback: str,
                    flags: Sequence[str] = (), salt: str = "",
                    directory: Path | None = None) -> Path | None:
    """The shared library built from ``source``, compiled now unless already cached.

    Parameters
    ----------
    source : the whole C translation unit, or C files and headers by file name (every
        ``.c`` file is compiled and linked into the one library; an include directive in quotes finds
        the headers beside them)
    name : base name of the library file
    what : who asks, for the log (``"NMPC codegen"``, ``"estimation"``)
    fallback : what the caller does without the library, for the warning
    flags : further compiler and linker flags (after :data:`CFLAGS`)
    salt : extra text hashed with the source (e.g. the version of a library the code targets)
    directory : cache directory (default :func:`cache_dir`)

    Returns
    -------
    Path of the shared library, or None (with a logged warning: once per process when no
    compiler is found) when there is no compiler or the compilation fails.
    """
    if no_compiler(what, fallback):
        return None
    cc = _compiler_command()[1]
    lib = library_path(source, name, flags=flags, salt=salt, directory=directory)
    directory = lib.parent
    if lib.is_file():
        if _complete(lib):
            with contextlib.suppress(OSError):  # marks it used (see Pruning); a read-only cache still serves
                os.utime(lib)
            return lib
        # loading a library cut short kills the process (SIGBUS), so build it again
        log.warning("%s: the cached %s is truncated; compiling it again", what, lib)
    with tempfile.TemporaryDirectory(prefix="fw_build_") as tmp:
        c_files = []
        for fname, text in _files(source, name).items():
            (Path(tmp) / fname).write_bytes(text)
            if fname.endswith(".c"):
                c_files.append(str(Path(tmp) / fname))
        tmp_lib = Path(tmp) / f"{name}.so"
        t0 = time.perf_counter()
        # the flags come after the sources so that libraries named there resolve their symbols
        proc = subprocess.run([*cc, *CFLAGS, f"-I{tmp}", *c_files, "-o", str(tmp_lib), *flags, "-lm"],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            log.warning("%s: compilation failed; %s:\n%s", what, fallback, proc.stderr[-2000:])
            return None
        # a name of this process and thread: concurrent builders never write into one file
        part = lib.with_suffix(f".so.{os.getpid()}.{threading.get_ident()}.tmp")
        try:
            directory.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(tmp_lib, part)
            with open(part, "rb") as fh:  # the data on disk before the name: no truncated
                os.fsync(fh.fileno())     # library after a crash
            os.replace(part, lib)  # atomic for concurrent builders
        except OSError as exc:  # a read-only or full cache: this process goes without
            with contextlib.suppress(OSError):
                part.unlink(missing_ok=True)  # no partial copy left in the cache
            log.warning("%s: cannot store the compiled library in %s (%s); %s", what, directory, exc, fallback)
            return None
        log.info("%s: compiled %s in %.1f s", what, lib, time.perf_counter() - t0)
    prune_cache(directory)
    return lib


def prune_cache(directory: Path | None = None, *, older_than_s: float = PRUNE_AFTER_S) -> list[Path]:
    """Remove the libraries of the cache not used (loaded or built) for ``older_than_s``
    seconds, and temporary files of builders that died as long ago. Returns what was removed."""
    directory = Path(directory) if directory is not None else cache_dir()
    cutoff = time.time() - older_than_s
    removed = []
    for path in [*directory.glob("*.so"), *directory.glob("*.so.*.tmp")]:
        with contextlib.suppress(OSError):  # gone already, or not ours to remove
            if path.stat().st_mtime < cutoff:
                path.unlink()
                removed.append(path)
    if removed:
        log.info("native cache: removed %d unused files from %s", len(removed), directory)
    return removed


def _complete(path: Path) -> bool:
    """False when ``path`` is an ELF file shorter than its own headers say.

    A cached library can be cut short (a crash before its data reached the disk, a full
    disk when the cache was copied); ``dlopen`` maps such a file and the process dies of
    SIGBUS on the first page past its end, so it must never be loaded. A file that is not
    ELF is left to ``dlopen``, which rejects garbage with an error.

    Parameters
    ----------
    path : the shared library

    Returns
    -------
    Whether the program headers, every loaded segment and the section headers lie inside
    the file.
    """
    data = path.read_bytes()
    if data[:4] != b"\x7fELF":
        return len(data) >= 4  # an empty file is a library cut short too
    wide, order = data[4:5] == b"\x02", "<" if data[5:6] == b"\x01" else ">"
    # ELF64 / ELF32: e_phoff and e_shoff; e_phentsize, e_phnum, e_shentsize and e_shnum;
    # a program header's p_type, p_offset and p_filesz
    offsets, counts, segment = (("QQ", 32), ("HHHH", 54), "I4xQ16xQ") if wide else (("II", 28), ("HHHH", 42), "II8xI")
    try:
        phoff, shoff = struct.unpack_from(order + offsets[0], data, offsets[1])
        phentsize, phnum, shentsize, shnum = struct.unpack_from(order + counts[0], data, counts[1])
        ends = [phoff + phentsize * phnum, shoff + shentsize * shnum]
        for i in range(phnum):
            p_type, p_offset, p_filesz = struct.unpack_from(order + segment, data, phoff + i * phentsize)
            if p_type == 1:  # PT_LOAD
                ends.append(p_offset + p_filesz)
    except struct.error:  # the headers themselves are cut
        return False
    return max(ends) <= len(data)


IEEE_FLAGS: tuple[str, ...] = ("-ffp-contract=off", "-fno-fast-math")
"""Flags of C that must give the numbers of the Python code it transcribes: no fused
multiply-adds (gcc contracts by default where the target has them, e.g. ARM), IEEE
semantics."""

_loaded: dict[str, ctypes.CDLL | None] = {}
"""Libraries of this process by path (its name holds the hash of its sources); None: unavailable."""
_LOAD_LOCK = threading.Lock()
"""Held while a library is built and loaded."""


def open_library(path: Path, declare: Callable[[ctypes.CDLL], None]) -> ctypes.CDLL:
    """The compiled library at ``path`` loaded with ``ctypes`` once per process, its
    functions declared by ``declare`` (``restype``/``argtypes``).

    Raises
    ------
    OSError : the file cannot be loaded
    AttributeError : a function ``declare`` names is missing
    """
    key = str(path)
    lib = _loaded.get(key)
    if lib is None:
        with _LOAD_LOCK:
            lib = _loaded.get(key)
            if lib is None:
                lib = ctypes.CDLL(key)
                declare(lib)
                _loaded[key] = lib
    return lib


def load_library(source: Sources, name: str, *, what: str, fallback: str,
                 declare: Callable[[ctypes.CDLL], None], flags: Sequence[str] = IEEE_FLAGS) -> ctypes.CDLL | None:
    """The library of ``source`` loaded with ``ctypes`` (compiled once per cache, loaded once
    per process, :func:`open_library`), or None with a logged warning (see :func:`compile_library`).

    Parameters
    ----------
    source : the C translation unit (:func:`package_source`), or files by name
    name, what, fallback, flags : as for :func:`compile_library`
    declare : sets ``restype``/``argtypes`` of the functions the caller uses
    """
    key = str(library_path(source, name, flags=flags))
    if key in _loaded:
        return _loaded[key]
    with _LOAD_LOCK:  # threads of one process (a Dask worker's) build and load it once
        if key not in _loaded:
            path = compile_library(source, name, what=what, fallback=fallback, flags=flags)
            lib = None
            if path is not None:
                try:
                    lib = ctypes.CDLL(str(path))
                    declare(lib)
                except (OSError, AttributeError) as exc:
                    log.warning("%s: cannot load %s (%s); %s", what, path, exc, fallback)
                    lib = None
            _loaded[key] = lib
        return _loaded[key]


class NativeHandle:
    """A C object of a loaded library: ``<prefix>_create(*args)`` makes it, ``<prefix>_free``
    frees it when this handle goes.

    Parameters
    ----------
    lib : the library (``<prefix>_create`` and ``<prefix>_free`` declared)
    prefix : the functions' common prefix
    args : what ``<prefix>_create`` takes (ctypes values or objects ``argtypes`` converts)

    Raises
    ------
    MemoryError : ``<prefix>_create`` returned NULL
    """

    def __init__(self, lib: ctypes.CDLL, prefix: str, *args) -> None:
        self._lib = lib
        self._free = getattr(lib, f"{prefix}_free")
        self._ctx = ctypes.c_void_p(getattr(lib, f"{prefix}_create")(*args))
        if not self._ctx.value:
            raise MemoryError(f"{prefix}_create failed")

    @property
    def ctx(self) -> ctypes.c_void_p:
        """The C object (valid while this handle lives)."""
        return self._ctx

    def __del__(self) -> None:
        ctx = getattr(self, "_ctx", None)
        if ctx is not None and ctx.value:
            self._free(ctx)
            self._ctx = None
