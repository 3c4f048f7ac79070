"""The command line a student meets first: help on every option, --version, one quiet flag, preset lists."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

import pytest

from pipeline.cli import COMMANDS, build_parser
from pipeline.kinds import KINDS
from tests.helpers import ROOT


def _subparser(command: str) -> argparse.ArgumentParser:
    parser = build_parser(command)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


def _options(parser: argparse.ArgumentParser):
    """Every argument of ``parser`` but argparse's own -h."""
    return [a for a in parser._actions if not isinstance(a, argparse._HelpAction)]


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_option_of_every_command_has_help(command):
    """No option or positional without --help text; a hidden one (help suppressed) is an alias of a shown one."""
    options = _options(_subparser(command))
    shown = {a.dest for a in options if a.help is not argparse.SUPPRESS}
    for action in options:
        name = "/".join(action.option_strings) or action.dest
        if action.help is argparse.SUPPRESS:
            assert action.dest in shown, f"cranberry {command} {name}: hidden, but no shown option sets {action.dest}"
        else:
            assert action.help and action.help.strip(), f"cranberry {command} {name}: no --help text"


def test_the_top_level_options_have_help():
    assert all(a.help for a in _options(build_parser()))


def test_version_comes_from_the_package_metadata(cranberry):
    from importlib.metadata import version

    proc = cranberry("--version")
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"cranberry {version('cranberry-bog')}"


def test_one_spelling_of_the_quiet_flag():
    """Every command that can show progress takes --quiet; simulate's older --no-progress still works, hidden."""
    for command in ("analyze", "track", "simulate"):
        assert "--quiet" in _subparser(command)._option_string_actions, command
    spelled = {
        s for command in COMMANDS for a in _options(_subparser(command)) for s in a.option_strings if "progress" in s
    }
    assert spelled == {"--no-progress"}
    alias = _subparser("simulate")._option_string_actions["--no-progress"]
    assert alias.help is argparse.SUPPRESS and alias.dest == "quiet"
    args = build_parser("simulate").parse_args(["simulate", "--no-progress"])
    assert args.quiet is True


@pytest.mark.parametrize("kind", list(KINDS))
def test_render_list_describes_every_preset_without_out(cranberry, kind):
    from pipeline.kinds import KINDS as registry

    presets = registry[kind].stages().presets
    proc = cranberry("render", kind, "--list")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert [line.split()[0] for line in lines] == list(presets)
    for line, note in zip(lines, presets.values()):
        assert line.endswith(note) and len(note.split()) >= 3, line


def test_render_without_out_is_one_line_exit_2(cranberry):
    proc = cranberry("render", "rise")
    assert proc.returncode == 2
    assert (
        proc.stderr.strip() == "cranberry render: error: --out is required (the scene folder to write), unless --list"
    )


def test_a_closed_pipe_ends_a_listing_quietly():
    """``cranberry render cluster --list | head -1``: the reader leaves early; no 'cannot write' error."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "pipeline.cli", "render", "cluster", "--list"],
        cwd=ROOT,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    proc.stdout.close()  # the reader is gone before the first line is written
    err = proc.stderr.read()
    assert proc.wait(timeout=60) in (0, 141)
    assert "cannot write" not in err and "Traceback" not in err


@pytest.mark.parametrize(
    "args, where, problem",
    [
        ((), "cranberry", "the following arguments are required: command"),
        (("frobnicate",), "cranberry", "invalid choice: 'frobnicate'"),
        (("analyze",), "cranberry analyze", "the following arguments are required: scene"),
        (("analyze", "videos/rise-120fps", "--speed", "3"), "cranberry analyze", "unrecognized arguments: --speed 3"),
        (("simulate", "--n", "3", "extra"), "cranberry simulate", "unrecognized arguments: extra"),
        (("simulate", "--n", "many"), "cranberry simulate", "argument --n: invalid int value: 'many'"),
        (("simulate", "--options-file", "no-such-args.txt"), "cranberry simulate", "--options-file no-such-args.txt"),
    ],
)
def test_an_argument_error_is_one_line_exit_2(cranberry, args, where, problem):
    """The problem in one line (no usage block) from the parser that found it, exit 2; --help stays whole."""
    proc = cranberry(*args)
    assert proc.returncode == 2 and proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and problem in lines[0], proc.stderr
    assert lines[0].startswith(f"{where}: error:") and lines[0].endswith(f"(see '{where} --help')")


def test_help_is_whole(cranberry):
    proc = cranberry("analyze", "--help")
    assert proc.returncode == 0 and proc.stdout.startswith("usage: cranberry analyze")
    assert "--detections" in proc.stdout and "--quiet" in proc.stdout
