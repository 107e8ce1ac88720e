"""``python -m pipeline <command>``: the command line (pipeline/cli.py)."""

import signal
import sys


def _stopped(signum: int, frame: object) -> None:
    # SIGTERM unwinds like Ctrl-C (the run's temporary directory is removed at exit), also while
    # the command line is still starting; the command itself says so in one line
    # (pipeline/boundary.py).
    raise SystemExit(128 + signum)


signal.signal(signal.SIGTERM, _stopped)

try:
    from pipeline.parallel import start_server

    # The commands whose stages run worker pools start the pools' fork server first: it imports
    # their modules on another core while this process imports the CLI and sets the stage up.
    POOL_MODULES = {
        "featurize": ["pipeline.stages.featurize"],
        "train": ["pipeline.training"],
        "evaluate": ["pipeline.runner"],
        "domain": ["pipeline.runner"],
    }
    if len(sys.argv) > 1 and sys.argv[1] in POOL_MODULES:
        from pipeline import runs
        from pipeline.errors import PipelineError

        try:
            runs.enter()  # the server and its workers keep their temporary files in the run's directory
            start_server(POOL_MODULES[sys.argv[1]])
        except (PipelineError, OSError):
            pass  # the command says what is wrong, in one line

    from pipeline.cli import main
except (KeyboardInterrupt, SystemExit) as stop:  # before the command began: nothing was written
    code = stop.code if isinstance(stop, SystemExit) and isinstance(stop.code, int) else 128 + signal.SIGINT
    sys.stderr.write(f"error: `python -m pipeline {' '.join(sys.argv[1:])}` stopped while starting; nothing written\n")
    sys.exit(code)

main()
