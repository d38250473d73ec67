"""The HTML page that shows a scene: the template, stylesheet and scripts in ``assets/``.

The page (``assets/page.html``) is a :class:`string.Template`; its ``$name``
placeholders are filled by :func:`render_page` only, each with a value of a known
kind:

* ``$title``: plain text, HTML-escaped here;
* ``$css``, ``$hud_js``, ``$boot_js``: the package's own asset files, inlined
  in ``<style>`` / ``<script>`` elements;
* ``$viewer_script``, ``$payload``: HTML elements built by the callers (the
  meshcat viewer script, the scene data).

Substituted text is never scanned for placeholders again, so a ``$`` in a
script or title is harmless; a placeholder without a value is a ``KeyError``.
"""

from __future__ import annotations

import functools
import html
from importlib.resources import files
from pathlib import Path
from string import Template

from .backend import meshcat_module
from .errors import ViewerError

#: The asset files, in ``dffsm/playback/assets/`` (package data, shipped in the wheel).
PAGE_TEMPLATE = "page.html"
STYLESHEET = "viewer.css"
HUD_SCRIPT = "hud.js"
EMBEDDED_BOOT = "boot_embedded.js"
LIVE_BOOT = "boot_live.js"


@functools.cache
def _asset(name: str) -> str:
    """The text of an asset file (read once per process)."""
    return (files("dffsm.playback") / "assets" / name).read_text(encoding="utf-8")


def _inline(name: str, end_tag: str) -> str:
    """An asset to inline in an element, which its text must not close early."""
    text = _asset(name)
    if end_tag in text.lower():
        raise ViewerError(f"the asset {name} contains {end_tag!r} and cannot be inlined")
    return text


def render_page(title: str, viewer_script: str, boot: str, payload: str = "") -> str:
    """``assets/page.html`` with every placeholder filled, the title escaped, the assets inlined.

    Args:
        title: Page title (plain text).
        viewer_script: The ``<script>`` element(s) that define ``MeshCat``.
        boot: Asset name of the script that loads the scene (:data:`EMBEDDED_BOOT`
            or :data:`LIVE_BOOT`).
        payload: HTML placed before the boot script (the embedded scene), or "".

    Returns:
        The HTML text.

    Raises:
        ViewerError: If an asset would close its element early.
    """
    return Template(_asset(PAGE_TEMPLATE)).substitute(
        title=html.escape(title),
        css=_inline(STYLESHEET, "</style"),
        hud_js=_inline(HUD_SCRIPT, "</script"),
        viewer_script=viewer_script,
        payload=payload,
        boot_js=_inline(boot, "</script"),
    )


def viewer_js() -> str:
    """The viewer script of meshcat (three.js and MeshCat.Viewer), safe to inline."""
    mc = meshcat_module()
    path = Path(mc.__file__).parent / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise ViewerError(f"meshcat's viewer script is missing: {path}; reinstall meshcat")
    return path.read_text(encoding="utf-8").replace("</script", "<\\/script")
