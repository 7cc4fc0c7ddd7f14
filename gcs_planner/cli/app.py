"""The Typer app every command module registers on, and the one way errors reach the terminal."""

from __future__ import annotations

from collections.abc import Callable
from functools import wraps
from typing import Any, TypeVar

import typer
from typer.core import TyperGroup

from gcs_planner.errors import FieldError, GcsError

# Options whose value may be left out: the option alone means the first value. Typer cannot
# declare that, so the group fills the value in before parsing (`--sitl` = `--sitl bundled`).
SITL_TARGETS = ("bundled", "px4", "ardupilot")
OPTIONAL_VALUES = {"--sitl": SITL_TARGETS}


class _Group(TyperGroup):
    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        return super().parse_args(ctx, with_optional_values(args))


def with_optional_values(args: list[str]) -> list[str]:
    out = list(args)
    for i in range(len(out) - 1, -1, -1):
        values = OPTIONAL_VALUES.get(out[i])
        if values is not None and (i + 1 == len(out) or out[i + 1] not in values):
            out.insert(i + 1, values[0])
    return out


app = typer.Typer(
    cls=_Group,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Plan safe, short UAV monitoring missions over agricultural fields (Hawary & Chipperfield).",
)

F = TypeVar("F", bound=Callable[..., Any])


def reports_errors(func: F) -> F:
    """Turn the tool's errors into `error: ...` lines and an exit code, never a traceback."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except FieldError as exc:
            for line in exc.problems:
                typer.echo(f"error: {line}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except GcsError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            typer.echo("error: interrupted", err=True)
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]
