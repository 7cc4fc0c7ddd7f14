"""Console-script entry point: the app with its command groups registered.

A group's module registers its commands on `app` when imported. `gcs-plan CMD ...` imports only
the group that defines CMD (each group has two or more commands, so the app keeps its subcommands),
so `validate` does not pay for the flight commands' imports; anything else (`--help`, no command,
an unknown name) imports every group, listed in this order. `from gcs_planner.cli.main import app`
(tests, embedding) gets the app with every group.
"""

from __future__ import annotations

import gc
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


# A command allocates a few million objects and keeps most of them (the imports alone several
# hundred thousand), so at Python's default threshold of 700 new objects the collector runs about 390
# times in `plan missions/estate.geojson --endurance-s 1500`, 0.3-0.6 s of its 3-5 s (mostly the
# few full collections, each walking every object kept); at 50 000, 4 times and 0.1 s, the same
# peak memory. A process setting: the command's, not the library's.
GC_THRESHOLD = 50_000


def main() -> None:
    gc.set_threshold(GC_THRESHOLD, *gc.get_threshold()[1:])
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
