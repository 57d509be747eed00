"""Exception hierarchy of gaitlab.

Every error gaitlab raises on purpose derives from :class:`GaitlabError`. Subclasses carry the
context a user needs to fix the input (file, column, joint, frame range, valid names). Errors of
Pinocchio, yourdfpy and file formats are re-raised as gaitlab errors with the original chained.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import PurePath

__all__ = [
    "AnthropometryError",
    "FormatError",
    "GaitlabError",
    "GapError",
    "JointNotFound",
    "MarkerNotFound",
    "ModeError",
    "ModelError",
    "ShapeError",
    "TrajectoryError",
    "UnitsError",
]


class GaitlabError(Exception):
    """Root of all gaitlab errors."""


class AnthropometryError(GaitlabError, ValueError):
    """Body mass, height or a segment table is out of range."""


class ShapeError(GaitlabError, ValueError):
    """An array has the wrong shape."""

    def __init__(self, what: str, expected: str, got: tuple[int, ...]) -> None:
        self.what = what
        self.expected = expected
        self.got = tuple(got)
        super().__init__(f"expected {what} of shape {expected}, got {self.got}")


class JointNotFound(GaitlabError, KeyError):
    """A joint name is not one of the public joint names."""

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        self.name = name
        self.valid = tuple(valid)
        super().__init__(f"unknown joint {name!r}; valid joints are: {', '.join(self.valid)}")

    def __str__(self) -> str:  # KeyError would otherwise repr() the message
        return str(self.args[0])


class TrajectoryError(GaitlabError, ValueError):
    """A joint-angle trajectory is not usable (time, stance, values)."""


class FormatError(GaitlabError, ValueError):
    """A file does not follow its documented format; the message names the file."""

    def __init__(self, path: object, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")

    @classmethod
    def wrap(cls, path: object, exc: BaseException) -> FormatError:
        """``exc`` about the file at ``path`` as a FormatError, without naming the file twice
        when ``exc``'s message already starts with its path or its name."""
        message = str(exc)
        text = str(path)
        for prefix in (f"{text}: ", f"{PurePath(text).name}: "):
            if message.startswith(prefix):
                return cls(path, message[len(prefix) :])
        return cls(path, message)


class ModelError(GaitlabError, RuntimeError):
    """Building or loading the rigid-body model failed."""


class MarkerNotFound(GaitlabError, KeyError):
    """Required markers are missing; lists which are needed and which the file has."""

    def __init__(self, missing: Iterable[str], available: Iterable[str], source: str = "") -> None:
        self.missing = tuple(missing)
        self.available = tuple(available)
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(
            f"{where}missing markers {', '.join(self.missing)}; the file has: {', '.join(self.available)}"
        )

    def __str__(self) -> str:
        return str(self.args[0])


class GapError(GaitlabError, ValueError):
    """A marker has a gap longer than the fillable length."""

    def __init__(self, marker: str, first: int, last: int, max_gap: int, source: str = "") -> None:
        self.marker, self.first, self.last, self.max_gap, self.source = marker, first, last, max_gap, source
        where = f"{source}: " if source else ""
        super().__init__(
            f"{where}marker {marker!r} is missing in frames {first}-{last} ({last - first + 1} frames), "
            f"longer than the {max_gap}-frame gaps that are filled; trim the trial or raise max_gap"
        )


class UnitsError(GaitlabError, ValueError):
    """Lengths are implausible for the declared or detected unit (mm/m mix-ups)."""


class ModeError(GaitlabError, ValueError):
    """An analysis mode cannot run on this input (e.g. force-plate mode without plates)."""
