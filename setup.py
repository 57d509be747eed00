"""Builds gaitlab's two compiled cores as extension modules; everything else is in pyproject.toml.

The recipes (sources, flags, headers) are those of ``gaitlab/compiled.py``, which also builds
them at run time when an install could not. Both extensions are optional: where
one fails to build (no compiler, no Pinocchio or Eigen headers) the install goes on and gaitlab
says at run time which slower path it takes.
"""

from __future__ import annotations

import importlib
import sys
import types
from pathlib import Path
from typing import Any

from setuptools import Extension, setup

_HERE = Path(__file__).resolve().parent
# gaitlab/compiled.py (with the standard-library-only modules it imports) runs without
# gaitlab/__init__.py, which needs the dependencies that are not installed yet
_package = types.ModuleType("gaitlab")
_package.__path__ = [str(_HERE / "gaitlab")]
sys.modules["gaitlab"] = _package
compiled = importlib.import_module("gaitlab.compiled")


def extension(core: Any) -> Extension | None:
    """``core`` as an optional setuptools extension, or None when its headers are missing."""
    posix = sys.platform != "win32"
    if core.pinocchio and not posix:
        print(f"gaitlab: not building {core.module}: only POSIX compilers are set up for it")
        return None
    try:
        include_dirs = [str(d) for d in core.include_dirs()]
    except compiled.CoreUnavailable as exc:
        print(f"gaitlab: not building {core.module}: {exc}")
        return None
    return Extension(
        core.module,
        sources=[core.source.relative_to(_HERE).as_posix()],
        include_dirs=include_dirs,
        define_macros=[*core.macros(), ("GAITLAB_EXTENSION", None)],
        # -g0: no debug information (the interpreter's own flags ask for it)
        extra_compile_args=[*core.compile_args, "-g0"] if posix else [],
        libraries=list(core.libraries) if posix else [],
        language="c++" if core.source.suffix == ".cpp" else "c",
        optional=True,
    )


setup(ext_modules=[ext for ext in map(extension, (compiled.DTW_CORE, compiled.STEPPING_LOOP)) if ext])
