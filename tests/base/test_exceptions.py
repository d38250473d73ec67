"""The errors of dffsm: one root type, so a caller catches them all."""

from __future__ import annotations

import dffsm


def test_errors_share_the_root_type():
    for exc in (
        dffsm.UnknownNameError,
        dffsm.InvalidOptionError,
        dffsm.InvalidParameterError,
        dffsm.ShapeError,
        dffsm.InertiaError,
        dffsm.XacroArgumentError,
        dffsm.RobotDescriptionError,
        dffsm.UnsupportedJointError,
    ):
        assert issubclass(exc, dffsm.DffsmError)
