"""Console-script entry point: the app with every command group registered."""

from __future__ import annotations

import importlib
import sys

from gcs_planner.cli.app import app, handle_sigterm

# Each module registers its commands on `app` when imported; --help lists them in this order.
COMMAND_GROUPS = ("field_commands", "plan_commands", "fly_commands")
for _group in COMMAND_GROUPS:
    importlib.import_module(f"gcs_planner.cli.{_group}")


def main() -> None:
    handle_sigterm()
    app(prog_name="gcs-plan")


if __name__ == "__main__":
    main()
    sys.exit(0)
