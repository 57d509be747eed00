"""Build, cache and load gaitlab's two compiled cores: one rule for both.

The cores are the DTW recursion (``distances/dtw_core.c``, called by ``dtw_backend.py``) and
the RK4 stepping loop (``synthesis/stepping_compiled.cpp``, called by ``stepping_compiled.py``).
Each is one source file shipped beside the module that calls it through ctypes (which lets go
of the GIL during a call). ``pip install`` builds each as the extension module ``_<stem>``
beside its source (``setup.py`` takes the recipe from here); :func:`load` uses that build when
it was made from the source shipped beside it and, for the stepping loop, against the
Pinocchio that is loaded now. Otherwise (an edited checkout, another Pinocchio, an install
that could not build) it compiles the source once into the cache: ``$GAITLAB_CACHE_DIR``, else
``$XDG_CACHE_HOME/gaitlab``, else ``~/.cache/gaitlab``, under a name hashing the source and the
command, written under a unique temporary name and renamed into place so that parallel
processes never load half a file. A run-time build says so first with a
:class:`CompiledCodeWarning`; the callers warn the same way when they fall back to Python.

Only the standard library (and gaitlab modules that import nothing else) may be imported here:
``setup.py`` imports this module without ``gaitlab/__init__.py``, before gaitlab's dependencies
are installed.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import os
import platform
import re
import shutil
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

from gaitlab.errors import CompiledCodeWarning, CoreUnavailable
from gaitlab.files import atomic_path, user_cache_dir

__all__ = [
    "DTW_CORE",
    "STEPPING_LOOP",
    "CompiledCodeWarning",
    "Core",
    "CoreUnavailable",
    "cache_dir",
    "load",
    "ready",
    "warn",
]

_PACKAGE_DIR = Path(__file__).resolve().parent


def warn(message: str) -> None:
    """Issue ``message`` as a :class:`CompiledCodeWarning` (attributed past gaitlab's own frames)."""
    warnings.warn(message, CompiledCodeWarning, stacklevel=4)


@dataclass(frozen=True)
class Core:
    """One compiled core: its source file and how to compile it.

    ``package`` holds the source ``source_name`` and the extension ``_<stem>`` built from it;
    ``compiler`` is the environment variable naming the compiler and its default;
    ``pinocchio`` says the source is compiled against the Pinocchio, Boost and Eigen headers
    of the ``pin`` and ``cmeel-eigen`` wheels (header-only: nothing is linked).
    """

    package: str
    source_name: str
    compiler: tuple[str, str]
    compile_args: tuple[str, ...]
    defines: tuple[str, ...] = ()
    libraries: tuple[str, ...] = ()
    pinocchio: bool = False
    build_time: str = "a second"

    @property
    def source(self) -> Path:
        return _PACKAGE_DIR.joinpath(*self.package.split(".")[1:], self.source_name)

    @property
    def module(self) -> str:
        """Dotted name of the extension module ``pip install`` builds from the source."""
        return f"{self.package}._{Path(self.source_name).stem}"

    def source_bytes(self) -> bytes:
        try:
            return self.source.read_bytes()
        except OSError as exc:  # the install did not ship it
            raise CoreUnavailable(f"cannot read the source of {self.module}: {exc}") from exc

    def source_tag(self) -> str:
        """Hash of the source: a build records it, :func:`load` compares it with the shipped file."""
        return hashlib.sha256(self.source_bytes()).hexdigest()[:16]

    def include_dirs(self) -> list[Path]:
        """Header folders; raises :class:`CoreUnavailable` when a needed one is missing."""
        if not self.pinocchio:
            return []
        prefix = pinocchio_prefix()
        eigen = prefix / "include" / "eigen3"
        if not (eigen / "Eigen").is_dir():
            raise CoreUnavailable(f"no Eigen headers under {eigen} (pip install cmeel-eigen)")
        return [prefix / "include", eigen]

    def macros(self) -> list[tuple[str, str | None]]:
        """Preprocessor definitions, the source tag included (as a C string literal)."""
        pairs = [(d.partition("=")[0], d.partition("=")[2] or None) for d in self.defines]
        return [*pairs, ("GAITLAB_SOURCE_TAG", f'"{self.source_tag()}"')]


DTW_CORE = Core("gaitlab.distances", "dtw_core.c", ("CC", "cc"), ("-O3",), libraries=("m",))
STEPPING_LOOP = Core(
    "gaitlab.synthesis",
    "stepping_compiled.cpp",
    ("CXX", "g++"),
    ("-O3", "-std=c++17"),
    defines=(
        "NDEBUG",  # a release build, as the wheel: no debug asserts (they abort on NaN states)
        "BOOST_MPL_LIMIT_LIST_SIZE=30",
        "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
        "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
        "BOOST_FUSION_INVOKE_MAX_ARITY=12",
    ),
    pinocchio=True,
    build_time="30-90 s",
)


def pinocchio_prefix() -> Path:
    """The install prefix holding Pinocchio's headers (the wheels' ``cmeel.prefix``), found
    from where ``pinocchio`` would be imported from, without importing it."""
    spec = importlib.util.find_spec("pinocchio")
    if spec is None or spec.origin is None:
        raise CoreUnavailable("Pinocchio is not installed (pip install pin)")
    for parent in Path(spec.origin).resolve().parents:
        if (parent / "include" / "pinocchio").is_dir():
            return parent
    raise CoreUnavailable(f"no Pinocchio headers in any folder above {spec.origin}")


def header_version(prefix: Path) -> str:
    """``PINOCCHIO_VERSION`` as the headers under ``prefix`` define it."""
    try:
        config = (prefix / "include" / "pinocchio" / "config.hpp").read_text()
    except OSError as exc:
        raise CoreUnavailable(f"cannot read Pinocchio's version from its headers: {exc}") from exc
    found = re.search(r'define\s+PINOCCHIO_VERSION\s+"([^"]+)"', config)
    return found.group(1) if found else "unknown"


def cache_dir() -> Path:
    """``$GAITLAB_CACHE_DIR``, else gaitlab's folder in the user cache (:func:`gaitlab.files.user_cache_dir`)."""
    if os.environ.get("GAITLAB_CACHE_DIR"):
        return Path(os.environ["GAITLAB_CACHE_DIR"]).expanduser()
    return user_cache_dir()


def _command(core: Core, out: Path) -> list[str]:
    compiler = os.environ.get(*core.compiler)
    defines = [f"-D{name}" if value is None else f"-D{name}={value}" for name, value in core.macros()]
    includes = [f"-I{d}" for d in core.include_dirs()]
    libraries = [f"-l{name}" for name in core.libraries]
    return [compiler, *core.compile_args, "-fPIC", "-shared", *defines, *includes, str(core.source),
            "-o", str(out), *libraries]  # fmt: skip


def _cache_target(core: Core) -> Path:
    """Where the run-time build of ``core`` for this source, command and machine lives."""
    key = hashlib.sha256(" ".join(_command(core, Path("out"))).encode())
    key.update(core.source_bytes())
    key.update(f"{platform.machine()} {sys.platform}".encode())
    if core.pinocchio:
        key.update(header_version(pinocchio_prefix()).encode())
    return cache_dir() / f"_{core.source.stem}-{key.hexdigest()[:16]}.so"


def _installed(core: Core) -> Path | None:
    """The extension ``pip install`` built, if there is one (found, not imported)."""
    spec = importlib.util.find_spec(core.module)
    return Path(spec.origin) if spec is not None and spec.origin else None


_opened: dict[Path, ctypes.CDLL] = {}


def _open(path: Path) -> ctypes.CDLL:
    if path not in _opened:
        _opened[path] = ctypes.CDLL(str(path))
    return _opened[path]


def _mismatch(core: Core, lib: ctypes.CDLL, pinocchio: str | None) -> str | None:
    """Why a loaded library does not fit the shipped source and the loaded Pinocchio, or None."""
    lib.gaitlab_source_tag.restype = ctypes.c_char_p
    built_from = lib.gaitlab_source_tag().decode()
    if built_from != core.source_tag():
        return f"was built from another {core.source_name} ({built_from or 'untagged'}, shipped {core.source_tag()})"
    if core.pinocchio:
        lib.gaitlab_pinocchio_version.restype = ctypes.c_char_p
        built_against = lib.gaitlab_pinocchio_version().decode()
        if built_against != pinocchio:
            return f"was built against Pinocchio {built_against}, but Pinocchio {pinocchio} is loaded"
    return None


def ready(core: Core, pinocchio: str | None = None) -> tuple[ctypes.CDLL | None, str]:
    """The core's library if it is usable with no build (installed and current, or in the
    cache), else None; with where it came from, or why there is none.

    ``pinocchio``: the version of the loaded Pinocchio (``pinocchio.__version__``), for a core
    compiled against its headers.
    """
    installed = _installed(core)
    if installed is None:
        why = f"the extension {core.module} is not installed"
    else:
        try:
            lib = _open(installed)
            mismatch = _mismatch(core, lib, pinocchio)
        except (OSError, AttributeError, CoreUnavailable) as exc:  # not loadable, or untagged
            mismatch = f"cannot be used ({exc})"
        if mismatch is None:
            return lib, f"installed extension {installed.name}"
        why = f"the installed {installed.name} {mismatch}"
    try:
        target = _cache_target(core)
    except CoreUnavailable as exc:
        return None, f"{why}; {exc}"
    if target.exists():
        try:
            lib = _open(target)
            if _mismatch(core, lib, pinocchio) is None:
                return lib, f"cache build {target}"
        except (OSError, AttributeError):
            pass
    return None, why


def load(core: Core, pinocchio: str | None = None) -> tuple[ctypes.CDLL, str]:
    """The core's library and where it came from, compiling the source into the cache first
    when no usable build exists (with a :class:`CompiledCodeWarning` before the wait).

    Raises:
        CoreUnavailable: no usable build and none can be made (no compiler, no headers, a
            failed build); the message says why.
    """
    lib, why = ready(core, pinocchio)
    if lib is not None:
        return lib, why
    target = _cache_target(core)  # raises CoreUnavailable when headers are missing
    compiler = os.environ.get(*core.compiler)
    if sys.platform == "win32" or shutil.which(compiler) is None:
        raise CoreUnavailable(f"{why}, and there is no compiler to build it ({compiler!r} not found)")
    warn(
        f"gaitlab: compiling {core.source_name} into {target.parent} ({why}); this takes {core.build_time}, once"
    )
    try:
        with atomic_path(target) as temp:  # a racing process loads one complete build or the other
            run = subprocess.run(_command(core, temp), capture_output=True, text=True, timeout=900)
            if run.returncode != 0:
                raise CoreUnavailable(f"{why}; compiling {core.source_name} failed:\n{run.stderr[-4000:]}")
    except (OSError, subprocess.SubprocessError) as exc:
        raise CoreUnavailable(
            f"{why}; compiling {core.source_name} into {target.parent} failed: {exc}"
        ) from exc
    try:
        lib = _open(target)
    except OSError as exc:
        raise CoreUnavailable(f"{why}; the fresh build {target.name} does not load: {exc}") from exc
    mismatch = _mismatch(core, lib, pinocchio)
    if mismatch is not None:
        raise CoreUnavailable(f"the fresh build {target.name} {mismatch}")
    return lib, f"cache build {target}"
