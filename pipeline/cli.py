"""The ``cranberry`` command: one subcommand per pipeline step.

Each subcommand lives in its own module exposing ``add_arguments(parser)``
and ``run(args) -> int``; this file only dispatches. A
:class:`~pipeline.core.errors.CranberryError`, or an OSError writing the results (a
read-only, full or missing folder), becomes one line on stderr and exit status 2; so does an argument
error (an unknown option, a missing or malformed value), named by the subcommand whose parser found it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading

#: subcommand -> (module, one-line help)
COMMANDS = {
    "analyze": ("pipeline.commands.analyze", "analyse one scene folder into measurement.json"),
    "track": ("pipeline.commands.track", "detect the berries of a scene frame by frame (detections CSV)"),
    "summary": ("pipeline.commands.summary", "collect measurement.json files into summary.csv"),
    "figures": ("pipeline.commands.figures", "regenerate the paper's figures for a scene kind"),
    "render": ("pipeline.commands.render", "render a synthetic scene folder with known truth"),
    "simulate": ("pipeline.simulation.simulate", "run the N-body aggregation model of the paper"),
    "report": ("pipeline.commands.report", "write results/report.html: every scene, figures, benchmarks"),
    "section": ("pipeline.commands.section", "rebuild summary and report from what was measured; list failed scenes"),
    "grade": ("pipeline.commands.grade", "grade students' submitted values (CSV) against measurements or truth"),
    "practice": ("pipeline.commands.practice", "render a practice set: one synthetic scene per student"),
    "exercise": ("pipeline.commands.exercise", "write a notebook's student version (solution cells emptied)"),
    "crosscheck": ("pipeline.commands.crosscheck", "compare a berry's density from its rise and its floating height"),
    "calibrate-lens": (
        "pipeline.commands.calibrate_lens",
        "calibrate a phone's lens from a checkerboard clip (lens file)",
    ),
    "calibrate": ("pipeline.commands.calibrate", "mark a scene's ruler, roi and waterline on a local web page"),
}


class _Version(argparse.Action):
    """``--version``: the version in the installed package's metadata (read only when asked, as it is slow)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = version("cranberry-bog")
        except PackageNotFoundError:
            text = "unknown (the cranberry-bog package is not installed: pip install -e .)"
        print(f"cranberry {text}")
        parser.exit()


class _Parser(argparse.ArgumentParser):
    """An argument error is one line on stderr naming the problem, exit status 2 (argparse's usage block is
    for ``--help``, which stays whole); its subcommands' parsers are of this class too."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported (fast start, no unneeded imports)."""
    parser = _Parser(prog="cranberry", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action=_Version, help="print the installed version and exit")
    sub = parser.add_subparsers(dest="command", required=True, help="the step to run (cranberry COMMAND --help)")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module, _parser=p)
        if name == command:
            importlib.import_module(module).add_arguments(p)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM (``scancel``, Snakemake stopping a job, ``kill``): unwinds as Ctrl-C does, so the atomic writes
    and the driver's clean-up run and nothing half-written is left, and exits 143 (128 + SIGTERM)."""


def _terminated(signum, frame):
    raise Terminated


def main(argv: list[str] | None = None) -> int:
    import warnings

    from pipeline.core.errors import CranberryError, format_warning

    warnings.formatwarning = format_warning  # ours say "cranberry: warning", a library's keep their source
    if threading.current_thread() is threading.main_thread():  # (main() called from a test's thread: no handler)
        signal.signal(signal.SIGTERM, _terminated)  # a batch system's cancel ends as Ctrl-C does

    argv = sys.argv[1:] if argv is None else argv
    command = next((a for a in argv if not a.startswith("-")), None)
    args, extra = build_parser(command if command in COMMANDS else None).parse_known_args(argv)
    if extra:  # argparse leaves them to the top-level parser, which would not name the subcommand
        args._parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except CranberryError as exc:
        print(f"cranberry {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (``cranberry render cluster --list | head``): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error when Python flushes
        return 141  # 128 + SIGPIPE, as a shell reports a writer killed by a closed pipe
    except OSError as exc:  # a read-only, full or missing output folder: the file and the reason, one line
        where = exc.filename or "output"
        print(f"cranberry {args.command}: error: {where}: cannot write ({exc.strerror or exc})", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(
            f"cranberry {args.command}: {'terminated' if isinstance(exc, Terminated) else 'interrupted'}",
            file=sys.stderr,
        )
        return 143 if isinstance(exc, Terminated) else 130


if __name__ == "__main__":
    sys.exit(main())
