"""A Griffe extension for the docs build: Sphinx cross-reference roles as links.

The package's Google-style docstrings refer to other objects the Sphinx way,
``:func:`load_robot```, ``:class:`~dffsm.results.Result```, which mkdocstrings'
Google parser leaves as literal text. Before the docstrings are parsed, this
extension rewrites each role as an optional cross-reference: a link to the
object's entry in the API reference when the reference has one, and plain code
when it does not (a private module, a name without a docstring), never a warning.
A leading ``~`` shows the last part of the name only, as in Sphinx.
"""

from __future__ import annotations

import html
import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|attr|data|exc|obj|const):`(?P<target>[^`]+)`")


def _resolve(obj: griffe.Object, name: str) -> str:
    """The full path ``name`` stands for in the scope of ``obj`` (``name`` when unknown)."""
    if name.startswith(f"{obj.package.name}."):
        return name
    head, _, rest = name.partition(".")
    try:
        path = obj.resolve(head)
    except griffe.NameResolutionError:
        return name
    return f"{path}.{rest}" if rest else path


def _link(obj: griffe.Object, match: re.Match[str]) -> str:
    """The cross-reference one role becomes."""
    target = match["target"].strip()
    short = target.startswith("~")
    name = target.lstrip("~").rstrip("()")
    title = name.rsplit(".", 1)[-1] if short else name
    identifier = html.escape(_resolve(obj, name), quote=True)
    code = f"<code>{html.escape(title)}</code>"
    return f'<autoref identifier="{identifier}" optional>{code}</autoref>'


def _walk(obj: griffe.Object) -> None:
    """Rewrite the roles in ``obj``'s docstring and in those of its own members."""
    if obj.docstring is not None and ":" in obj.docstring.value:
        obj.docstring.value = ROLE.sub(lambda match: _link(obj, match), obj.docstring.value)
    for member in obj.members.values():
        if not member.is_alias:
            _walk(member)


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles in every docstring of a package once it is loaded."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        """Walk the loaded package.

        Args:
            pkg: The package.
            **kwargs: What else Griffe passes.
        """
        _walk(pkg)
