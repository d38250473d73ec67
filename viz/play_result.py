"""Example: replay a dffsm result in meshcat, live or as an offline HTML page.

Usage (from the repository root, with the project installed in .venv)::

    .venv/bin/dffsm run sims/paper.toml --out out/paper --duration 20
    .venv/bin/python viz/play_result.py out/paper              # live, Ctrl-C stops
    .venv/bin/python viz/play_result.py out/paper --html out/paper/view.html

The same as ``dffsm view`` / ``dffsm export``, written out with the Python API
(``dffsm.playback.viz``): build the scene once, then serve it or write it.
"""

from __future__ import annotations

import argparse
import time

from dffsm.playback.viz import LiveViewer, build_scene, scene_html
from dffsm.results import load_result


def main() -> None:
    """Parse the arguments, then serve the scene or write it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="results folder written by `dffsm run`")
    parser.add_argument("--html", help="write this HTML file instead of serving")
    parser.add_argument("--speed", type=float, default=1.0, help="playback speed factor")
    parser.add_argument("--fps", type=float, default=30.0, help="display rate [frames/s]")
    args = parser.parse_args()

    result = load_result(args.folder)
    scene = build_scene(result, fps=args.fps, speed=args.speed, loop=True)
    print(f"{scene.title}: {scene.n_frames} frames, t = {scene.times[0]:g}..{scene.times[-1]:g} s")

    if args.html:
        with open(args.html, "w", encoding="utf-8") as fh:
            fh.write(scene_html(scene))
        print(f"wrote {args.html}")
        return

    with LiveViewer() as viewer:  # a meshcat server on 127.0.0.1, stopped on exit
        viewer.load(scene)
        print(f"open {viewer.url}  (Ctrl-C stops)")
        try:
            while viewer.running:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
