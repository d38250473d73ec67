"""meshcat, imported on use, and the stand-ins that record what it would be sent.

meshcat is an optional dependency (``dffsm[viz]``): :func:`meshcat_module` imports it
or raises :class:`~dffsm.playback.errors.ViewerError` with an install hint.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ViewerError

_INSTALL_HINT = "pip install 'dffsm[viz]' (or: pip install meshcat)"


def meshcat_module() -> Any:
    """Import meshcat (and its geometry module), or say how to install it."""
    try:
        with warnings.catch_warnings():  # meshcat's server module imports a deprecated zmq API
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.geometry  # noqa: F401
            import meshcat.servers.zmqserver  # noqa: F401
    except ImportError as exc:
        raise ViewerError(
            f"the viewer needs meshcat, which is not installed: {_INSTALL_HINT}"
        ) from exc
    return meshcat


def pinocchio_visualizer_class() -> Any:
    """Pinocchio's ``MeshcatVisualizer`` class (meshcat imported on use, with its install hint)."""
    meshcat_module()
    from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer


def packb(obj: Any) -> bytes:
    """``obj`` packed as msgpack, as meshcat's viewer reads it."""
    import umsgpack

    return bytes(umsgpack.packb(obj))


def f32(a: np.ndarray) -> Any:
    """A float32 array as msgpack-lite's Float32Array extension (meshcat's encoding)."""
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(a, dtype="<f4").tobytes())


class _Recorder:
    """A meshcat window that keeps the lowered commands instead of sending them."""

    def __init__(self) -> None:
        self.commands: list[dict[str, Any]] = []

    def send(self, command: Any) -> None:
        self.commands.append(command.lower())


class _PoseCapture:
    """Stands in for the meshcat visualizer while Pinocchio displays one configuration.

    ``MeshcatVisualizer.display`` calls ``viewer[name].set_transform(T)`` per
    geometry; this keeps ``T`` per node name.
    """

    def __init__(self) -> None:
        self.poses: dict[str, list[np.ndarray]] = {}

    def __getitem__(self, name: str) -> _PoseNode:
        return _PoseNode(self, name)


@dataclass
class _PoseNode:
    capture: _PoseCapture
    name: str

    def set_transform(self, matrix: np.ndarray) -> None:
        self.capture.poses.setdefault(self.name, []).append(np.array(matrix, dtype=float))

    def set_property(self, key: str, value: Any) -> None:
        """Ignored (display only sets transforms)."""
