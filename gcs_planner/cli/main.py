"""Console-script entry point: the app with its command groups registered.

A group's module registers its commands on `app` when imported. `gcs-plan CMD ...` imports only
the group that defines CMD (each group has two or more commands, so the app keeps its subcommands),
so `validate` does not pay for the flight commands' imports; anything else (`--help`, no command,
an unknown name) imports every group, listed in this order. `from gcs_planner.cli.main import app`
(tests, embedding) gets the app with every group.
"""

from __future__ import annotations

import importlib
import sys
from typing import Any, NoReturn

from gcs_planner.cli import app as _app

COMMAND_GROUPS = ("field_commands", "plan_commands", "fly_commands")
GROUP_OF = {
    "validate": "field_commands",
    "show": "field_commands",
    "plan": "plan_commands",
    "export": "plan_commands",
    "pareto": "plan_commands",
    "upload": "fly_commands",
    "sitl": "fly_commands",
}


def register(argv: list[str]) -> None:
    """Import the command group(s) the command line needs."""
    name = next((a for a in argv if not a.startswith("-")), None)
    groups = (GROUP_OF[name],) if name in GROUP_OF else COMMAND_GROUPS
    for group in groups:
        importlib.import_module(f"gcs_planner.cli.{group}")


def stopped_while_loading(exc: KeyboardInterrupt) -> NoReturn:
    """Ctrl-C or SIGTERM while the commands load: nothing has been done yet; one line, no traceback."""
    term = isinstance(exc, _app.Terminated)
    sys.stderr.write("error: terminated (SIGTERM)\n" if term else "error: interrupted\n")
    sys.exit(_app.Terminated.exit_code if term else 130)


def main() -> None:
    _app.handle_sigterm()
    try:
        register(sys.argv[1:])
        try:
            _app.app(prog_name="gcs-plan")
        except SystemExit as exc:
            if exc.code == 130 and _app.SIGTERM_SEEN:  # SIGTERM while Typer parsed, outside the commands
                stopped_while_loading(_app.Terminated())
            raise
    except KeyboardInterrupt as exc:  # while the commands load, or between Typer and a command
        stopped_while_loading(exc)


def __getattr__(name: str) -> Any:
    if name == "app":
        register([])
        return _app.app
    raise AttributeError(name)


if __name__ == "__main__":
    main()
    sys.exit(0)
