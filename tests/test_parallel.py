"""pipeline/parallel.py: worker processes run on one thread, and a trial worker does not pay
for importing torch. Each check runs in its own process: a process has one fork server, made
with the first pool's preload list."""

from __future__ import annotations

import subprocess
import sys

from conftest import ROOT

PROBE = """
import sys
from pipeline.parallel import process_pool
with process_pool(1, [sys.argv[1]]) as pool:
    print(pool.submit(eval, "'torch' in __import__('sys').modules").result(),
          pool.submit(eval, "__import__('torch').get_num_threads()").result())  # imports torch if not yet
"""


def _worker_torch(preload: str) -> str:
    done = subprocess.run([sys.executable, "-c", PROBE, preload], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_a_trial_worker_does_not_import_torch_and_one_it_imports_runs_on_one_thread():
    assert _worker_torch("pipeline.runner") == "False 1"


def test_a_training_worker_has_torch_on_one_thread():
    assert _worker_torch("pipeline.training") == "True 1"


STARTED = """
import sys
from pipeline.parallel import process_pool, start_server
start_server([sys.argv[1]])
with process_pool(1, []) as pool:  # the running server's preload, not this pool's
    print(pool.submit(eval, "'pipeline.runner' in __import__('sys').modules").result())
"""


def test_a_server_started_early_is_the_one_pools_use_with_its_preload():
    done = subprocess.run(
        [sys.executable, "-c", STARTED, "pipeline.runner"], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "True"


# Ctrl-C as the pool starts a worker: after the fork server's fork, before the pool records
# the pid (the moment a user's Ctrl-C can land in; here every time).
INTERRUPTED_START = """
import multiprocessing.context, signal
from pipeline.parallel import process_pool

start = multiprocessing.context.ForkServerProcess.start

def start_then_ctrl_c(self):
    start(self)
    multiprocessing.context.ForkServerProcess.start = start  # once
    signal.raise_signal(signal.SIGINT)

multiprocessing.context.ForkServerProcess.start = start_then_ctrl_c
try:
    with process_pool(2, []) as pool:
        list(pool.map(abs, range(-6, 0)))
except KeyboardInterrupt:
    print("interrupted")
"""


def test_ctrl_c_while_a_pool_starts_a_worker_is_acted_on_once_it_has_started():
    # before, the worker the pool did not know of failed with a traceback here; in a stage
    # (test_faults' killed stages) it could take a known worker's stop sentinel instead, and
    # the pool's shutdown waited forever
    done = subprocess.run(
        [sys.executable, "-c", INTERRUPTED_START], capture_output=True, text=True, cwd=ROOT, timeout=30
    )
    assert (done.returncode, done.stdout.strip(), done.stderr) == (0, "interrupted", "")
