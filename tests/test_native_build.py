"""Run-time C compilation: the cache, and every way it can fail falling back with a warning."""

from __future__ import annotations

import ctypes
import json
import logging
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from harness import native_build

from support import without_compiler

pytestmark = pytest.mark.skipif(native_build.compiler() is None, reason="no C compiler")

SOURCE = "double fw_test_twice(double x) { return 2.0 * x; }\n"


def _declare(lib: ctypes.CDLL) -> None:
    lib.fw_test_twice.restype, lib.fw_test_twice.argtypes = ctypes.c_double, [ctypes.c_double]


def _load(**kw):
    return native_build.load_library(SOURCE, "fw_test", what="test", fallback="going without",
                                      declare=kw.pop("declare", _declare), **kw)


@pytest.fixture
def cache(monkeypatch, tmp_path):
    monkeypatch.setenv(native_build.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setattr(native_build, "_loaded", {})
    return tmp_path / "cache"


def test_compiles_once_and_loads_from_the_cache(cache, monkeypatch):
    lib = _load()
    assert lib.fw_test_twice(1.25) == 2.5
    built = list(cache.glob("fw_test_*.so"))
    assert len(built) == 1
    assert _load() is lib  # loaded once per process
    monkeypatch.setattr(native_build, "_loaded", {})
    inode = built[0].stat().st_ino
    runs = []
    run = subprocess.run
    monkeypatch.setattr(native_build.subprocess, "run", lambda *a, **kw: runs.append(a) or run(*a, **kw))
    assert _load().fw_test_twice(3.0) == 6.0  # a new process: from the cache, not rebuilt
    assert runs == [] and built[0].stat().st_ino == inode and list(cache.glob("*")) == built


def test_sources_by_file_name_compile_into_one_library(cache):
    """C files and a header by name (the NMPC's generated code and its driver): every .c
    file is compiled and linked, the header found beside them."""
    files = {"twice.h": b"double fw_twice(double x);\n",
             "twice.c": b"#include \"twice.h\"\ndouble fw_twice(double x) { return 2.0 * x; }\n",
             "quad.c": b"#include \"twice.h\"\ndouble fw_quad(double x) { return fw_twice(fw_twice(x)); }\n"}

    def declare(lib):
        lib.fw_quad.restype, lib.fw_quad.argtypes = ctypes.c_double, [ctypes.c_double]

    lib = native_build.load_library(files, "fw_test_files", what="test", fallback="-", declare=declare)
    assert lib.fw_quad(1.5) == 6.0
    other = native_build.library_path({**files, "twice.h": files["twice.h"] + b"\n"}, "fw_test_files")
    assert other != native_build.library_path(files, "fw_test_files")  # every file is in the hash


def test_the_cache_keeps_what_is_used_and_prunes_the_rest(cache):
    """Compiling a library removes the cached ones no source asked for in PRUNE_AFTER_S and
    stale temporary files; a library loaded since is marked used and kept."""
    used = native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-")
    stale = native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-", flags=("-O1",))
    temp = cache / "fw_test_0123456789abcdef.so.99.1.tmp"
    temp.write_bytes(b"half")
    long_ago = native_build.time.time() - native_build.PRUNE_AFTER_S - 60.0
    for p in (used, stale, temp):
        os.utime(p, (long_ago, long_ago))
    assert native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-") == used
    assert used.stat().st_mtime > long_ago + 1.0  # marked used by the cache hit
    fresh = native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-", flags=("-O2",))
    assert sorted(cache.iterdir()) == sorted([used, fresh])


def test_other_flags_are_another_library(cache):
    a = native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-")
    b = native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-", flags=("-O1",))
    assert a != b and a.is_file() and b.is_file()


def test_no_compiler(monkeypatch, tmp_path, caplog):
    without_compiler(monkeypatch, tmp_path)
    with caplog.at_level(logging.WARNING):
        assert _load() is None
    assert "test: no C compiler found" in caplog.text and "going without" in caplog.text


def test_a_compiler_command_with_arguments(cache, monkeypatch):
    """``$CC`` is a command, as ``make`` reads it: a compiler with options (or behind a
    wrapper such as ccache) is used, not taken for a missing compiler."""
    monkeypatch.setenv("CC", f"{native_build.compiler()} -Wall")
    assert native_build.compiler() is not None
    lib = _load()
    assert lib is not None and lib.fw_test_twice(1.25) == 2.5


def test_a_compiler_command_that_cannot_be_parsed(monkeypatch, tmp_path, caplog):
    monkeypatch.setenv("CC", "gcc 'unbalanced")
    monkeypatch.setenv(native_build.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(native_build, "_loaded", {})
    with caplog.at_level(logging.WARNING):
        assert native_build.compiler() is None and _load() is None
    assert "no C compiler found (CC=gcc 'unbalanced)" in caplog.text


def test_a_compilation_error(cache, caplog):
    with caplog.at_level(logging.WARNING):
        lib = native_build.load_library("this is not C", "fw_test_bad", what="test", fallback="going without",
                                        declare=_declare)
    assert lib is None
    assert "compilation failed; going without" in caplog.text and "error" in caplog.text
    assert not list(cache.glob("fw_test_bad*"))


def test_an_unwritable_cache(monkeypatch, tmp_path, caplog):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    monkeypatch.setenv(native_build.CACHE_ENV, str(blocker / "cache"))
    monkeypatch.setattr(native_build, "_loaded", {})
    with caplog.at_level(logging.WARNING):
        assert _load() is None
    assert "cannot store the compiled library" in caplog.text


def test_a_cache_that_fails_after_the_copy_keeps_no_partial_file(cache, monkeypatch, caplog):
    """A rename that fails (as a full disk can make the copy before it fail) leaves no
    temporary file behind in the cache."""
    def no_rename(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(native_build.os, "replace", no_rename)
    with caplog.at_level(logging.WARNING):
        assert _load() is None
    assert "cannot store the compiled library" in caplog.text and "No space left" in caplog.text
    assert list(cache.iterdir()) == []


def test_threads_building_one_library_at_once(cache, monkeypatch, caplog):
    """Two threads of one process (a Dask worker runs tasks in threads) compile the same
    library at the same instant: each stores its copy under its own temporary name, and
    both get the library (no 'cannot store' warning, no file written into by both)."""
    copy = shutil.copyfile
    both_copied = threading.Barrier(2, timeout=30)

    def copy_then_wait(src, dst):
        out = copy(src, dst)
        both_copied.wait()  # both copies made before either is renamed into place
        return out

    monkeypatch.setattr(native_build.shutil, "copyfile", copy_then_wait)
    paths = []

    def build():
        paths.append(native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-"))

    with caplog.at_level(logging.WARNING):
        threads = [threading.Thread(target=build) for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert "cannot store" not in caplog.text
    assert len(paths) == 2 and paths[0] == paths[1] and paths[0].is_file()
    assert [p.name for p in cache.iterdir()] == [paths[0].name]


def test_threads_loading_one_library_compile_it_once(cache, monkeypatch):
    runs = []
    run = subprocess.run

    def counted(*args, **kw):
        runs.append(args)
        return run(*args, **kw)

    monkeypatch.setattr(native_build.subprocess, "run", counted)
    start = threading.Barrier(4, timeout=30)
    libs = []

    def load():
        start.wait()
        libs.append(_load())

    threads = [threading.Thread(target=load) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(runs) == 1
    assert len(libs) == 4 and libs[0] is not None and all(lib is libs[0] for lib in libs)


def test_a_broken_cached_library(cache, monkeypatch, caplog):
    path = native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-",
                                        flags=native_build.IEEE_FLAGS)
    path.write_bytes(b"not a shared library")  # not ELF: for dlopen to reject
    with caplog.at_level(logging.WARNING):
        assert _load() is None
    assert "cannot load" in caplog.text


@pytest.mark.parametrize("keep", [0.0, 0.3, 0.9])
def test_a_truncated_cached_library_is_built_again(cache, keep):
    """A cached library cut short (a crash before its data reached the disk) would kill the
    process that maps it with SIGBUS: it is compiled again instead (in a child process,
    which is what a crash would take down)."""
    path = native_build.compile_library(SOURCE.encode(), "fw_test", what="test", fallback="-",
                                        flags=native_build.IEEE_FLAGS)
    whole = path.read_bytes()
    path.write_bytes(whole[:int(len(whole) * keep)])
    child = ("import ctypes, logging; logging.basicConfig(level=logging.WARNING)\n"
             "from harness import native_build\n"
             f"lib = native_build.load_library({SOURCE!r}, 'fw_test', what='test', fallback='going without',\n"
             "    declare=lambda lib: setattr(lib.fw_test_twice, 'restype', ctypes.c_double))\n"
             "print(lib.fw_test_twice(ctypes.c_double(1.5)))\n")
    root = Path(__file__).resolve().parent.parent
    proc = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, cwd=root,
                          env={**os.environ, "PYTHONPATH": str(root), native_build.CACHE_ENV: str(cache)})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "3.0"
    assert "is truncated; compiling it again" in proc.stderr
    assert len(path.read_bytes()) == len(whole) and native_build._complete(path)


def test_a_library_without_the_declared_function(cache, caplog):
    def declare_missing(lib):
        lib.fw_no_such_function.restype = ctypes.c_double

    with caplog.at_level(logging.WARNING):
        assert _load(declare=declare_missing) is None
    assert "cannot load" in caplog.text


def test_a_run_with_an_unusable_cache_still_flies(monkeypatch, tmp_path, caplog):
    """``harness run`` on JSBSim with the cache path blocked: a warning only if a C library is
    needed, a complete run directory (the autopilot and the estimators are numba's, cached apart)."""
    from harness.cli import main

    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    monkeypatch.setenv(native_build.CACHE_ENV, str(blocker / "cache"))
    monkeypatch.setattr(native_build, "_loaded", {})
    out = tmp_path / "run"
    with caplog.at_level(logging.WARNING):
        rc = main(["run", "line_crosswind", "--controller", "l1", "--duration", "3", "--out", str(out), "--no-rrd"])
    assert rc == 0
    assert (out / "metrics.json").is_file() and not (out / "INCOMPLETE").exists()
    assert "autopilot" not in caplog.text and "estimation" not in caplog.text
    codes = json.loads((out / "metrics.json").read_text())["code_paths"]
    assert codes["estimation"] == "numba" and codes["autopilot"] == "numba"
