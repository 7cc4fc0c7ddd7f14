import sys

from gcs_planner.cli.app import Terminated, handle_sigterm

handle_sigterm()  # before the commands load: SIGTERM during start-up unwinds like Ctrl-C too
try:
    from gcs_planner.cli.main import main
except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM while loading: nothing has been done yet
    term = isinstance(exc, Terminated)
    sys.stderr.write("error: terminated (SIGTERM)\n" if term else "error: interrupted\n")
    sys.exit(Terminated.exit_code if term else 130)

main()
