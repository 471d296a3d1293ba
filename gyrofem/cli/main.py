"""gyrofem: finite-element analysis of piezoelectric vibratory gyroscopes.

Start with "gyrofem run" (the whole chain on the built-in reference device), then
"gyrofem run CASE.toml -o OUT" on your own case file (see "Case file reference" in README.md).
Every subcommand has "--help"; most take "--json".

Output: commands that write several files take "-o/--output FOLDER" (a fresh or empty folder;
"--force" replaces a non-empty one whole). Options naming a single file ("--plot", "--vtu")
take a file name.

Errors: bad input is one line on stderr naming the field or file, exit code 2, nothing written;
Ctrl-C prints one line and ends the process by SIGINT (status 130 in the shell; a shell loop
stops too). An unexpected error prints one line asking for a bug report; set
GYROFEM_DEBUG=1 (or pass --debug) to see its traceback. GYROFEM_QUIET=1 silences the stage log;
GYROFEM_CACHE_DIR sets the superelement cache folder ("off" disables it).
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys

from gyrofem.version import __version__
from gyrofem.fem.errors import BUG_REPORT, DEBUG_ENV, GyrofemInputError, one_line, os_error_message

#: subcommand -> (module, one-line help). Each module exposes "add_arguments(parser)" and
#: "run(args) -> int" (cheap to import: heavy imports happen inside "run"); every subcommand,
#: including ones added later, goes through :func:`main`'s error boundary.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "run": ("gyrofem.cli.run", "run the whole chain on a case (default: the built-in reference device)"),
    "mesh": ("gyrofem.cli.mesh", "build the resonator mesh of a case file and write it (VTU + PNG)"),
    "modes": ("gyrofem.cli.modes", "natural modes, the n = 2 pair and its Bryan factor"),
    "harmonic": ("gyrofem.cli.harmonic", "harmonic response: admittance, transfer functions, k_eff"),
    "feedback": ("gyrofem.cli.feedback", "displacement/velocity feedback between nets: electrical spring and damper"),
    "reduce": ("gyrofem.cli.reduce", "two-mode reduced model of the resonator and its export"),
    "control": ("gyrofem.cli.control", "averaged control analysis (PLL, AGC, damping loop, FTR)"),
    "balance": ("gyrofem.cli.balance", "trim masses (or feedback gains) that null the n = 2 split"),
    "calibrate": ("gyrofem.cli.calibrate", "fit case parameters to measurements (bounded least squares)"),
    "tolerance": ("gyrofem.cli.tolerance", "Monte-Carlo tolerance study on Dask: yield, histograms, Sobol sensitivity"),
    "cache": ("gyrofem.cli.cache", "list or clear the cached superelement generation passes"),
    "flugge": ("gyrofem.cli.flugge", "exact Flügge solution of a thin cylinder with elastic ends"),
    "validate": ("gyrofem.cli.validate", "compare the FE model with exact and published solutions"),
}

EXIT_INPUT = 2          # bad input (case file, option, model file, output path)
EXIT_INTERRUPT = 130    # Ctrl-C (128 + SIGINT)
EXIT_BUG = 1            # unexpected exception
EXIT_TERMINATED = 143   # SIGTERM (128 + 15)


class _Terminated(BaseException):
    """SIGTERM turned into an exception, so the commands' ``finally`` blocks remove their temporary
    output folders before the process ends."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line and exit code 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(EXIT_INPUT, f"{self.prog}: error: {one_line(message)}\n")


def _available() -> dict[str, tuple[str, str]]:
    found = {}
    for name, (module, help_) in SUBCOMMANDS.items():
        try:
            if importlib.util.find_spec(module) is not None:
                found[name] = (module, help_)
        except ModuleNotFoundError:
            continue
    return found


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="gyrofem", description=__doc__.split("\n\n", 1)[0],
                     epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"gyrofem {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help=f"print the traceback of an unexpected error (same as {DEBUG_ENV}=1)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    parser.subcommand_parsers = {}
    for name, (module, help_) in _available().items():
        p = sub.add_parser(name, help=help_, description=help_)
        parser.subcommand_parsers[name] = p
        mod = importlib.import_module(module)
        mod.add_arguments(p)
        try:
            p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                           help=f"traceback of an unexpected error (same as {DEBUG_ENV}=1)")
        except argparse.ArgumentError:
            pass    # the subcommand defines its own --debug
        p.set_defaults(_module=module)
    return parser


def _debug(args) -> bool:
    return bool(getattr(args, "debug", False)) or os.environ.get(DEBUG_ENV, "") not in ("", "0")


def _say(prefix: str, message: str) -> None:
    print(f"{prefix}: {one_line(message)}", file=sys.stderr, flush=True)


def dispatch(args: argparse.Namespace) -> int:
    """Run the parsed subcommand inside the error boundary; return the exit code.

    * :class:`GyrofemInputError` (bad case, option, model file): its message, exit 2;
    * an OSError on a user path (unreadable input, unwritable output, missing folder): the path
      and the reason, exit 2;
    * MemoryError: one line suggesting a coarser mesh, exit 2;
    * KeyboardInterrupt: "interrupted", exit 130 (temporary outputs are removed by the
      commands' own "finally" blocks);
    * anything else is a bug: one line naming the exception and where to report it, exit 1;
      the traceback only with "--debug" or "GYROFEM_DEBUG=1".
    """
    prefix = f"gyrofem {args.command}"
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except GyrofemInputError as exc:
        _say(f"{prefix}: error", str(exc))
        return EXIT_INPUT
    except KeyboardInterrupt:
        _say(prefix, "interrupted (Ctrl-C); nothing was written")
        return EXIT_INTERRUPT
    except _Terminated:
        _say(prefix, "terminated (SIGTERM); nothing was written")
        return EXIT_TERMINATED
    except MemoryError as exc:
        if _debug(args):
            raise
        _say(f"{prefix}: error", f"out of memory ({exc or 'MemoryError'}): use a coarser [mesh] "
                                 "(the DOF estimate is checked against [analysis] max_dofs / --max-dofs)")
        return EXIT_INPUT
    except BrokenPipeError:
        return 0
    except OSError as exc:
        if _debug(args):
            raise
        _say(f"{prefix}: error", os_error_message(exc, "cannot access"))
        return EXIT_INPUT
    except Exception as exc:  # noqa: BLE001 - the boundary: every other exception is a bug
        if _debug(args):
            raise
        _say(f"{prefix}: internal error", f"{type(exc).__name__}: {exc} -- this is a bug in gyrofem "
             f"{__version__}: please report it on {BUG_REPORT} with the command line and the traceback "
             f"printed when it is run again with {DEBUG_ENV}=1")
        return EXIT_BUG


def main(argv: list[str] | None = None) -> int:
    """Parse, then :func:`dispatch`; return the exit code (130 after Ctrl-C). The "gyrofem"
    script runs :func:`console_main`, which wraps this."""
    try:
        parser = build_parser()
        args, extra = parser.parse_known_args(argv)
        if extra:   # reported by the subcommand's parser: "gyrofem run: error: unrecognized arguments"
            parser.subcommand_parsers.get(getattr(args, "command", None), parser).error(
                f"unrecognized arguments: {' '.join(extra)}")
    except KeyboardInterrupt:
        _say("gyrofem", "interrupted (Ctrl-C)")
        return EXIT_INTERRUPT
    if not getattr(args, "_module", None):
        parser.print_help(sys.stderr)
        return EXIT_INPUT
    import signal

    def _on_term(signum, frame):
        raise _Terminated()
    try:
        previous = signal.signal(signal.SIGTERM, _on_term)
    except ValueError:      # not the main thread: leave the default handling
        return dispatch(args)
    try:
        return dispatch(args)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _quiet_interrupt_hook(previous):
    """sys.excepthook that prints nothing for the KeyboardInterrupt :func:`console_main` re-raises
    (its one line is already on stderr) and hands every other exception to ``previous``."""
    def hook(kind, value, tb):
        if not issubclass(kind, KeyboardInterrupt):
            previous(kind, value, tb)
    return hook


def console_main() -> int:
    """Entry point of the "gyrofem" script and of "python -m gyrofem": :func:`main`, then end the
    process the way a Unix shell expects.

    Exit status: :func:`main`'s code, except after Ctrl-C. An interrupted command (partial output
    removed, one line printed, :data:`EXIT_INTERRUPT` from :func:`main`) re-raises
    KeyboardInterrupt with a silent ``sys.excepthook``, so CPython finalizes as usual and then
    ends the process *by SIGINT*, as it ends any interrupted Python program. The shell shows
    status 130 either way, but only a death by SIGINT tells a calling shell that the user
    interrupted: ``for c in *.toml; do gyrofem run "$c" ...; done`` then stops at the first
    Ctrl-C, where an ordinary ``exit(130)`` would make bash go on with the next case (bash's
    "wait and cooperative exit"; M. Cracauer, "Proper handling of SIGINT/SIGQUIT",
    https://www.cons.org/cracauer/sigint.html).

    This also makes the status deterministic. Under ``python -m``, CPython (3.10+) ends the
    process by SIGINT when a KeyboardInterrupt went through code run by ``exec``/``eval`` of a
    string, *even if it was caught later* (its flag ``_Py_UnhandledKeyboardInterrupt`` is set by
    ``run_eval_code_obj`` and only cleared by the next such call). ``dataclasses`` and
    ``namedtuple`` build their methods that way at import, so a Ctrl-C during a lazy import
    ended the process by SIGINT, and one at any other moment with status 130.

    :func:`main` itself (called in-process, e.g. by tests or a notebook) still returns 130.
    """
    code = main()
    if code == EXIT_INTERRUPT:
        sys.excepthook = _quiet_interrupt_hook(sys.excepthook)
        raise KeyboardInterrupt
    return code


if __name__ == "__main__":
    sys.exit(console_main())
