"""User-facing errors: each carries a one-line message the CLI prints as `error: ...`."""

from __future__ import annotations

from typing import Any

MAX_SHOWN = 60  # characters of a user's value a message quotes


def brief(value: Any, limit: int = MAX_SHOWN) -> str:
    """A value as a message quotes it: its repr, cut to `limit` characters (a 5000-character
    name or a 400-digit number must not become a 5000-character error line)."""
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # ints beyond the str-conversion limit, deep nesting
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


class GcsError(Exception):
    """Base of every error the CLI reports without a traceback."""

    exit_code = 2


class FieldError(GcsError):
    """The field file is malformed or inconsistent; `problems` holds one line per problem."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


class OptionError(GcsError):
    """A command-line or mission option has a bad value."""


class PlanningError(GcsError):
    """Planning cannot produce a safe route (unreachable checkpoint, grid too large, ...)."""


class SafetyError(GcsError):
    """The independent safety check found a violation: a bug, never written out."""

    exit_code = 3


class OutputError(GcsError):
    """An output cannot be written where -o points (not a directory, not a regular file, no space)."""


class MissionFileError(GcsError):
    """A .plan or .waypoints file cannot be read."""


class VehicleError(GcsError):
    """Talking to the vehicle failed (timeout, refused upload, verification mismatch)."""

    exit_code = 4
