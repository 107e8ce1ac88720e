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
