"""Every option's help says what it does and, where it has one, its default (issue 22 item 10:
"help without defaults or units in places")."""

from __future__ import annotations

import argparse
from collections.abc import Iterator

from aheadcover.cli.main import build_parser


def _options(parser: argparse.ArgumentParser, name: str) -> Iterator[tuple[str, argparse.Action]]:
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for sub, sp in a.choices.items():
                yield from _options(sp, f"{name} {sub}")
        elif a.option_strings and a.help is not argparse.SUPPRESS and not isinstance(
                a, argparse._HelpAction | argparse._VersionAction):
            yield name, a


def test_every_option_has_help_and_states_its_default() -> None:
    missing, no_default = [], []
    for name, a in _options(build_parser(), "aheadcover"):
        flag = f"{name} {a.option_strings[0]}"
        if not a.help:
            missing.append(flag)
        elif a.default not in (None, False) and "default" not in a.help:
            no_default.append(f"{flag} (default {a.default!r})")
    assert not missing, f"options without help: {missing}"
    assert not no_default, f"help that does not state the default: {no_default}"


def test_the_check_walks_every_command() -> None:
    names = {name for name, _ in _options(build_parser(), "aheadcover")}
    for cmd in ("cover", "min-speed", "live", "replay", "export", "selective", "optw",
                "bounds known", "bounds predictive", "sweep", "reproduce"):
        assert f"aheadcover {cmd}" in names, cmd
