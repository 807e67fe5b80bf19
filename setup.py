"""Build hook: ship the top-level ``aircraft/`` and ``scenarios/`` folders inside the wheel.

The repository keeps both folders at its top level; a wheel (``pip install .``, a git URL,
``pip wheel .``) gets copies as ``harness/_data/aircraft`` and ``harness/_data/scenarios``,
which ``harness/resources.py`` finds through ``importlib.resources``. An editable install
copies nothing and reads the checkout's folders. Everything else is in ``pyproject.toml``.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
DATA_FOLDERS = ("aircraft", "scenarios")


class BuildPyWithData(build_py):
    """``build_py`` that also copies :data:`DATA_FOLDERS` into ``harness/_data``."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        target = Path(self.build_lib) / "harness" / "_data"
        for name in DATA_FOLDERS:
            dest = target / name
            if dest.exists():
                shutil.rmtree(dest)
            shutil.copytree(HERE / name, dest, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))


setup(cmdclass={"build_py": BuildPyWithData})
