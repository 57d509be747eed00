"""One error hierarchy: every exception gaitlab defines lives in gaitlab.errors under GaitlabError."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import gaitlab
import gaitlab.errors as errors


def _modules() -> list[str]:
    return [m.name for m in pkgutil.walk_packages(gaitlab.__path__, "gaitlab.") if "__main__" not in m.name]


def test_every_exception_is_defined_in_errors_under_the_root() -> None:
    elsewhere = []
    for name in _modules():
        module = importlib.import_module(name)
        for attr, value in vars(module).items():
            if inspect.isclass(value) and issubclass(value, BaseException) and value.__module__ == name != "gaitlab.errors":
                elsewhere.append(f"{name}.{attr}")
    assert not elsewhere, f"exceptions defined outside gaitlab.errors: {elsewhere}"
    defined = [v for v in vars(errors).values() if inspect.isclass(v) and v.__module__ == "gaitlab.errors"]
    for cls in defined:
        assert issubclass(cls, (errors.GaitlabError, Warning)), f"{cls.__name__} is not a GaitlabError"
        assert cls.__name__ in errors.__all__, f"{cls.__name__} missing from gaitlab.errors.__all__"
    assert len(defined) == len(errors.__all__), "gaitlab.errors.__all__ names something it does not define"


def test_the_stage_modules_raise_the_same_classes_they_re_export() -> None:
    from gaitlab.batch import WorkerCrashed
    from gaitlab.distances import SubspaceError
    from gaitlab.loads import LoadError

    assert WorkerCrashed is errors.WorkerCrashed
    assert SubspaceError is errors.SubspaceError
    assert LoadError is errors.LoadError
    assert issubclass(errors.WorkerCrashed, errors.BatchError)
    assert issubclass(errors.NotFittedError, errors.ARMAError)


def test_errors_and_the_build_helper_import_only_the_standard_library() -> None:
    """setup.py loads gaitlab.compiled, and through it gaitlab.errors, before any dependency exists."""
    import ast
    import sys
    from pathlib import Path

    package = Path(errors.__file__).parent
    for name in ("errors.py", "files.py", "compiled.py"):
        tree = ast.parse((package / name).read_text())
        top = [
            (a.name if isinstance(node, ast.Import) else node.module or "").split(".")[0]
            for node in tree.body
            if isinstance(node, (ast.Import, ast.ImportFrom))
            for a in (node.names if isinstance(node, ast.Import) else [node])
        ]
        outside = sorted({m for m in top if m not in sys.stdlib_module_names and m not in ("gaitlab", "__future__")})
        assert not outside, f"gaitlab/{name} imports {outside} at module level"
