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


class TomlError(ValueError):
    """A file that is not valid TOML: not UTF-8, nested too deep, or bad syntax."""


def read_toml(path: str | Path) -> dict[str, Any]:
    """A TOML file's tables, with ``tomllib`` (``tomli`` before Python 3.11), as UTF-8 only.

    Args:
        path: The file.

    Returns:
        Its tables as plain data.

    Raises:
        OSError: If it cannot be read.
        TomlError: If it is not UTF-8 (as TOML requires), nests too deep for the
            parser, or is not valid TOML.
    """
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise TomlError(
            f"not UTF-8 (byte 0x{raw[exc.start]:02x} at offset {exc.start}); "
            "TOML files are UTF-8: re-save it as UTF-8"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TomlError(str(exc)) from None
    except RecursionError:
        raise TomlError("nested too deep (arrays or tables inside each other)") from None
