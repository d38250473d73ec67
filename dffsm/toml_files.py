"""Reading TOML files: ``tomllib`` on Python 3.11+, its ``tomli`` backport before."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib  # type: ignore[import-not-found]

__all__ = ["TomlError", "read_toml"]

#: What a file that is not valid TOML raises.
TomlError = tomllib.TOMLDecodeError


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file.

    Args:
        path: The file.

    Returns:
        Its tables as plain data.

    Raises:
        OSError: If it cannot be read.
        TomlError: If it is not valid TOML.
    """
    return tomllib.loads(Path(path).read_text())
