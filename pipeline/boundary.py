"""The command line's error boundary: whatever goes wrong, one line, and exit status 2.

Every command runs inside :func:`command` and the command line inside :class:`OneLineGroup`:

- an error caused by input (:class:`~pipeline.errors.PipelineError`, or an ``OSError`` of a file)
  is its message on one line, ``error: <file or key>: <what>``;
- a usage error (an unknown command or option, a missing argument) is one line too, not
  click's box;
- anything else is a bug: one line saying so, naming the command and the exception, and the
  path of a log file (``.pipeline/logs/``) that holds the traceback. ``--debug`` (or
  ``PIPELINE_DEBUG=1``) prints the traceback instead;
- Ctrl-C and SIGTERM unwind the command (every output in progress is discarded, its
  temporaries removed) and say so in one line, with the shell's status 128 + signal;
- Python warnings (numpy's overflow warnings, say) are kept back: a failing command's one line
  says what went wrong, a bug's log holds them, and a command that succeeds shows them.

Exit status 2 for every error, as for a usage error.
"""

from __future__ import annotations

import os
import signal
import sys
import time
import traceback
import warnings
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Any

import typer
from typer.core import TyperGroup

from pipeline.errors import PipelineError

LOG_DIR = Path(".pipeline/logs")
_ENTRY = False  # the process is the command line's (python -m pipeline …): it exits after the command


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def debug() -> bool:
    return os.environ.get("PIPELINE_DEBUG", "") not in ("", "0")


class OneLineGroup(TyperGroup):
    """The top-level command group: usage errors as one line, exit 2."""

    def main(self, args: Any = None, prog_name: str | None = None, *a: Any, standalone_mode: bool = True, **kw: Any):
        global _ENTRY
        _ENTRY = _ENTRY or (args is None and standalone_mode)  # the real command line, not a test's runner
        if _ENTRY:
            from pipeline import runs

            runs.forget_inherited()
        try:
            # type: ignore: mypy fears *a reaches standalone_mode; click's callers pass it by keyword
            rv = super().main(args, prog_name, *a, standalone_mode=False, **kw)  # type: ignore[misc]
            code = rv if isinstance(rv, int) else 0
        except typer.TyperException as err:  # click's usage errors (typer vendors click)
            ctx = getattr(err, "ctx", None)
            if type(err).__name__ == "NoArgsIsHelpError":  # a bare command: its help, as asked
                typer.echo(ctx.get_help() if ctx is not None else "")
                code = 0
            else:
                where = ctx.command_path if ctx is not None else (prog_name or "python -m pipeline")
                typer.echo(f"error: {where}: {_one_line(err.format_message())} (see {where} --help)", err=True)
                code = getattr(err, "exit_code", 2)
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            code = 1
        if standalone_mode:
            sys.exit(code)
        return code


def _terminate(signum: int, frame: object) -> None:
    # SIGTERM (dvc, a timeout, kill) unwinds like Ctrl-C, so every output in progress is
    # discarded and its temporary files removed.
    raise SystemExit(128 + signum)


def _what(fn: Callable) -> str:
    """The command as the user typed it, for the bug report."""
    if _ENTRY:
        return " ".join(["python -m pipeline", *sys.argv[1:]])
    return fn.__name__.replace("_", " ")


def _bug(fn: Callable, err: BaseException, caught: list[warnings.WarningMessage]) -> str:
    """Write the traceback to a log file; the line that says where it is."""
    what = _what(fn)
    text = "".join(traceback.format_exception(err))
    if caught:
        text += "\nwarnings:\n" + "".join(
            warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught
        )
    if debug():
        sys.stderr.write(text)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    log = LOG_DIR / f"{fn.__name__}-{stamp}-{os.getpid()}.log"
    try:
        LOG_DIR.mkdir(parents=True, exist_ok=True)
        log.write_text(f"{what}\n\n{text}")
        where = f"the traceback is in {log}"
    except OSError:
        where = "the traceback could not be written to .pipeline/logs (run with --debug to see it)"
    return f"bug: `{what}` failed with {type(err).__name__}: {_one_line(err)[:300]} ({where}; please report it)"


def command(isolate: bool = True) -> Callable[[Callable], Callable]:
    """The error boundary of one command (see the module docstring).

    ``isolate``: run the command's processes in a run directory of their own
    (:func:`pipeline.runs.enter`; not for commands that start long-lived processes of other
    tools, e.g. DVC's queue workers, which would outlive it).
    """

    def wrap(fn: Callable) -> Callable:
        @wraps(fn)
        def run(*args: Any, **kwargs: Any) -> Any:
            signal.signal(signal.SIGTERM, _terminate)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("default")
                try:
                    if _ENTRY and isolate:
                        from pipeline import runs

                        runs.enter()
                    result = fn(*args, **kwargs)
                except (typer.Exit, typer.TyperException):
                    raise  # the command line's own: an exit status, a usage error
                except PipelineError as err:
                    message = _one_line(err)
                except OSError as err:  # a file that cannot be read or written: name it
                    if err.filename is not None:
                        message = f"{err.filename}: {err.strerror or type(err).__name__}"
                    else:
                        message = f"{type(err).__name__}: {_one_line(err) or 'input/output error'}"
                except MemoryError:
                    message = "out of memory (a count or size in params too large for this machine?)"
                except KeyboardInterrupt:
                    typer.echo(f"error: `{_what(fn)}` interrupted (Ctrl-C); no output written", err=True)
                    raise typer.Exit(128 + signal.SIGINT) from None
                except SystemExit as err:
                    if err.code in (None, 0):
                        raise
                    if not (isinstance(err.code, int) and err.code > 128):  # a library that called sys.exit
                        message = _bug(fn, err, caught)
                        typer.echo(f"error: {message}", err=True)
                        raise typer.Exit(2) from None
                    name = signal.Signals(err.code - 128).name if err.code - 128 in signal.valid_signals() else ""
                    typer.echo(f"error: `{_what(fn)}` stopped by {name or err.code}; no output written", err=True)
                    raise
                except BaseException as err:  # any other: a bug (a Rust panic is no Exception)
                    if isinstance(err, GeneratorExit):
                        raise
                    message = _bug(fn, err, caught)
                else:
                    for w in caught:  # nothing failed: the warnings are worth seeing
                        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
                    return result
            typer.echo(f"error: {message}", err=True)
            raise typer.Exit(2)

        run.inside_boundary = True  # type: ignore[attr-defined]  # tests/test_faults.py checks every command
        return run

    return wrap
