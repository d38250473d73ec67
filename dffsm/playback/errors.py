"""What the playback raises: the viewer fails, its port is taken, the robot or overlay differs."""

from __future__ import annotations

from ..exceptions import DffsmError

__all__ = ["OverlayError", "PortInUseError", "RobotMismatchError", "ViewerError"]


class ViewerError(DffsmError):
    """The viewer cannot run: meshcat missing, or its server failed or stopped."""


class PortInUseError(ViewerError):
    """The web port asked for is taken.

    Attributes:
        port: The port number.
    """

    def __init__(self, port: int) -> None:
        """The message suggests another ``--port``, or none at all to take a free one."""
        super().__init__(
            f"port {port} on 127.0.0.1 is already in use (another viewer or web server?); "
            "pick another one with --port, or leave --port out to take a free one"
        )
        self.port = port


class RobotMismatchError(DffsmError):
    """A result whose arrays do not fit the robot it names (or the one given).

    Attributes:
        robot: The robot's source.
    """

    def __init__(self, robot: str, why: str) -> None:
        """``why`` leads the message; the robot's source follows it, in parentheses."""
        super().__init__(f"result is from another robot: {why} (robot {robot})")
        self.robot = robot


class OverlayError(DffsmError):
    """Results that cannot be drawn together.

    None was given, the labels do not match them, their robot layouts differ, or a
    time window holds none of a result's samples.
    """
