"""Every ``seatopt`` subcommand's ``--help`` ends with worked examples, and every argument's
help says what it is and gives an example (``e.g. ...``), as ``seatopt.cli.options.add_command``
promises."""

from __future__ import annotations

import argparse

import pytest

from seatopt.cli import build_parser


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


COMMANDS = _subcommands()


def test_the_commands_are_all_there():
    assert set(COMMANDS) == {"curves", "describe", "target", "bench", "run", "validate", "export", "sweep",
                             "collect", "pareto", "compare", "table11", "replay", "ride", "comfort",
                             "seat-test", "report", "sensitivity"}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_ends_with_examples_of_the_command(name):
    text = COMMANDS[name].format_help().rstrip()
    head, sep, examples = text.rpartition("\nexamples:\n")
    assert sep and head, f"seatopt {name} --help has no examples section at its end"
    lines = examples.splitlines()
    assert lines and all(line.strip().startswith(f"seatopt {name}") for line in lines), lines


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_argument_gives_an_example(name):
    missing = [a.dest for a in COMMANDS[name]._actions
               if not isinstance(a, argparse._HelpAction) and "e.g." not in (a.help or "")]
    assert not missing, f"seatopt {name}: arguments without 'e.g.' in their help: {missing}"


def test_shared_options_are_the_same_objects_everywhere():
    # --seeds/--set/--workers/--scheduler/--out/--fresh are defined once (cli.options) and
    # shared as parent parsers: one help text, one parser of their values
    def action(cmd: str, flag: str) -> argparse.Action:
        return next(a for a in COMMANDS[cmd]._actions if flag in a.option_strings)

    for flag, cmds in {"--seeds": ("run", "sweep", "pareto", "table11"),
                       "--set": ("run", "sweep", "pareto", "validate"),
                       "--workers": ("run", "sweep", "table11"), "--scheduler": ("run", "sweep"),
                       "--out": ("run", "sweep", "pareto"), "--fresh": ("run", "table11")}.items():
        assert len({id(action(c, flag)) for c in cmds}) == 1, flag
    assert len({id(action(c, "--set")) for c in ("curves", "ride", "comfort")}) == 1
