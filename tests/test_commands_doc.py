"""The README's command table is the parser's (harness.commands_doc), and the README stays a
five-minute read whose links resolve."""

from __future__ import annotations

import re
from pathlib import Path

from harness.commands_doc import commands_markdown

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def test_the_readme_holds_the_generated_command_table():
    assert commands_markdown() in README, ("README.md's command table is stale: replace it with "
                                           "python -c 'from harness.commands_doc import commands_markdown; "
                                           "print(commands_markdown())'")


def test_every_subcommand_is_in_the_table_with_its_help():
    table = commands_markdown()
    for name in ("run", "compare", "sysid", "reproduce", "list", "schema", "sweep", "tune"):
        assert f"`harness {name}" in table


def test_the_readme_is_at_most_200_lines_and_its_links_resolve():
    assert len(README.splitlines()) <= 200
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README):
        if "://" not in target:
            assert (ROOT / target).exists(), target
