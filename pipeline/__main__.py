"""``python -m pipeline <command>``: the command line (pipeline/cli.py)."""

import sys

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

    runs.enter()  # the server and its workers keep their temporary files in the run's directory
    start_server(POOL_MODULES[sys.argv[1]])

from pipeline.cli import main  # noqa: E402

main()
