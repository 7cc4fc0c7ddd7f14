"""The Typer app every command module registers on, and the one way errors reach the terminal."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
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


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that it unwinds the same way: outputs whole or none, exit 143."""

    exit_code = 128 + signal.SIGTERM


SIGTERM_SEEN: list[bool] = []  # Typer turns a KeyboardInterrupt outside the commands into a silent 130


def handle_sigterm() -> None:
    """Make SIGTERM behave like SIGINT (the default would end the process without any cleanup)."""

    def raise_terminated(_signum: int, _frame: object) -> None:
        SIGTERM_SEEN.append(True)
        raise Terminated

    with contextlib.suppress(ValueError, AttributeError):  # not the main thread / no SIGTERM
        signal.signal(signal.SIGTERM, raise_terminated)
        if sys.unraisablehook is not _redeliver_swallowed:
            _PREVIOUS_HOOK.append(sys.unraisablehook)
            sys.unraisablehook = _redeliver_swallowed


_PREVIOUS_HOOK: list[Callable[[Any], object]] = []
REDELIVER_S = 0.01


def _redeliver_swallowed(unraisable: Any) -> None:
    """A signal handler runs between any two bytecodes, so its exception may land in a weakref
    callback or a `__del__` (an import's module-lock callback, in one CI run), where Python prints
    and drops it and the command goes on. Send the signal again to the main thread from a timer
    thread, so that the handler runs once more outside the hook (a real signal, not a flag, so that
    a blocking call in the main thread is interrupted too)."""
    exc = unraisable.exc_value
    if not isinstance(exc, KeyboardInterrupt):
        _PREVIOUS_HOOK[0](unraisable)
        return
    signum = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
    main = threading.main_thread().ident
    assert main is not None
    timer = threading.Timer(REDELIVER_S, signal.pthread_kill, args=(main, signum))
    timer.daemon = True
    timer.start()


MAX_LINE = 1000


def _one_line(text: str) -> str:
    """A message as one line of bounded length, whatever it quotes (a safety net: messages quote
    user values through errors.brief)."""
    text = " ".join(text.split("\n"))
    return text if len(text) <= MAX_LINE else text[: MAX_LINE - 3] + "..."


def reports_errors(func: F) -> F:
    """Turn the tool's errors into `error: ...` lines and an exit code, never a traceback."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except FieldError as exc:
            for line in exc.problems:
                typer.echo(f"error: {_one_line(line)}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except GcsError as exc:
            typer.echo(f"error: {_one_line(str(exc))}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except Terminated:
            typer.echo("error: terminated (SIGTERM)", err=True)
            raise typer.Exit(Terminated.exit_code) from None
        except KeyboardInterrupt:
            typer.echo("error: interrupted", err=True)
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]
