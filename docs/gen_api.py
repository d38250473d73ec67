"""Generate the API reference and the command-line reference at build time (mkdocs-gen-files).

The pages are not stored in the repository: every ``mkdocs build`` walks the
package tree as it is, so a module that moves, appears or goes away moves,
appears or goes away in the reference with no list to keep in step.

- ``reference/``: one page per public module of ``dffsm`` (no path component
  starting with ``_``), each a ``::: dffsm.x.y`` directive that mkdocstrings
  renders from the docstrings, and ``reference/SUMMARY.md``, the nested
  navigation that mkdocs-literate-nav reads.
- ``cli-options.md``: ``--help`` of ``dffsm`` and of every subcommand, taken from
  the parser that ``dffsm.cli.build_parser`` builds.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import mkdocs_gen_files

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "dffsm"


def public_modules() -> list[tuple[str, ...]]:
    """The dotted paths of the package's public modules and subpackages, sorted.

    A module is public when no part of its dotted path starts with ``_``, and it is
    documented when every folder above it is a package (has an ``__init__.py``).

    Returns:
        One tuple of name parts per module (``("dffsm", "model", "robot")``); a
        package is its folder's parts (its ``__init__.py``).
    """
    found = []
    for path in sorted((ROOT / PACKAGE).rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(part.startswith("_") for part in parts):
            continue  # a private module, or one inside a private package
        folders = (ROOT.joinpath(*parts[:i]) for i in range(1, len(parts)))
        if not all((folder / "__init__.py").is_file() for folder in folders):
            continue  # in a folder that is no package (yet): not importable as dffsm.x.y
        found.append(parts)
    return found


def write_api_reference() -> None:
    """One page per public module under ``reference/``, and the navigation for them."""
    nav = mkdocs_gen_files.Nav()
    for parts in public_modules():
        is_package = (ROOT.joinpath(*parts) / "__init__.py").is_file()
        doc = Path(*parts, "index.md") if is_package else Path(*parts).with_suffix(".md")
        ident = ".".join(parts)
        nav[parts] = doc.as_posix()
        with mkdocs_gen_files.open(Path("reference", doc), "w") as page:
            page.write(f"::: {ident}\n")  # the module's heading is the page's title
    with mkdocs_gen_files.open("reference/SUMMARY.md", "w") as summary:
        summary.writelines(nav.build_literate_nav())


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The parser's subcommands, in the order ``--help`` lists them."""
    for action in parser._actions:  # argparse keeps them there and nowhere public
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices.items())
    return {}


def write_cli_reference() -> None:
    """``cli-options.md``: the help of ``dffsm`` and of each subcommand, as argparse prints it."""
    os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal; fix the width for the page
    from dffsm.cli import build_parser  # the package is installed in the docs environment

    parser = build_parser()
    parser.prog = "dffsm"
    lines = [
        "# Every option",
        "",
        "Generated when the site is built from the parser `dffsm` itself uses",
        "(`dffsm.cli.build_parser`), so it is the `--help` of the installed version.",
        "[The command line](cli.md) explains the commands with examples.",
        "",
        "## `dffsm`",
        "",
        "```text",
        parser.format_help().rstrip(),
        "```",
        "",
    ]
    for name, sub in _subcommands(parser).items():
        lines += [f"## `dffsm {name}`", "", "```text", sub.format_help().rstrip(), "```", ""]
    with mkdocs_gen_files.open("cli-options.md", "w") as page:
        page.write("\n".join(lines))


write_api_reference()
write_cli_reference()
