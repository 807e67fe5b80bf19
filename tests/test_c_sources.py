"""The hand-written C: ``.c`` files shipped as package data (no C inside a Python module),
each compiling with ``-Wall -Wextra -Werror`` as the harness compiles it."""

from __future__ import annotations

import re
import subprocess
import tomllib
from pathlib import Path

import pytest

from controllers.guidance.nmpc import native, solver
from controllers.guidance.nmpc.ocp import shared_ocp
from harness import native_build

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("harness", "controllers")
#: Every hand-written C file, and the flags the harness compiles it with besides CFLAGS.
C_SOURCES: dict[str, tuple[str, ...]] = {
    "controllers/guidance/nmpc/rti_driver.c": (),
}
WARNINGS = ("-Wall", "-Wextra", "-Werror")


def test_these_are_all_the_c_sources() -> None:
    found = {str(p.relative_to(ROOT)) for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.c")}
    assert found == set(C_SOURCES)


def test_no_python_module_holds_c() -> None:
    """C lives in .c files: no Python file of the packages includes a header."""
    hits = [f"{p.relative_to(ROOT)}:{i}" for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))
            for i, line in enumerate(p.read_text().splitlines(), 1) if re.search(r"#\s*include\b", line)]
    assert hits == []


def test_the_packages_ship_their_c_sources() -> None:
    """pyproject.toml declares the .c files package data (the wheel carries them: .ci/run
    checks the built wheel and flies from it), and the loader finds each beside its module."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    data = cfg["tool"]["setuptools"]["package-data"]
    assert "*.c" in data["*"]
    for rel in C_SOURCES:
        package, name = ".".join(Path(rel).parent.parts), Path(rel).name
        assert native_build.package_source(package, name) == (ROOT / rel).read_bytes()


@pytest.fixture(scope="module")
def generated_header(tmp_path_factory) -> Path:
    """The folder of the CasADi-generated header the RTI driver includes (a short horizon)."""
    out = tmp_path_factory.mktemp("generated")
    for name, text in solver.generate_c(solver.native_functions(shared_ocp(10), 1e-4)).items():
        (out / name).write_bytes(text)
    return out


@pytest.mark.skipif(native_build.compiler() is None, reason="no C compiler")
@pytest.mark.parametrize("rel", sorted(C_SOURCES))
def test_compiles_without_warnings(rel, tmp_path, request) -> None:
    flags = [*native_build.CFLAGS, *C_SOURCES[rel], *WARNINGS]
    if rel.endswith("rti_driver.c"):
        if not native.available():
            pytest.skip("casadi ships no HPIPM headers")
        flags += [f"-I{request.getfixturevalue('generated_header')}", f"-I{native.CASADI_DIR}/include"]
    proc = subprocess.run([native_build.compiler(), *flags, "-c", str(ROOT / rel), "-o", str(tmp_path / "x.o")],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
