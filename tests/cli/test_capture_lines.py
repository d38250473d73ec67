"""What `dffsm run` prints of a capture and its detumbling, read off summary.json's figures."""

from __future__ import annotations

from dffsm.commands.run import _capture_line, _detumble_line

CLOSED = {"closed": True, "time_s": 6.72, "distance_m": [0.00488, 0.00498],
          "relative_speed_mps": [0.0114, 0.0113], "impulse_Ns": 0.237,
          "peak_contact_force_N": 0.0, "peak_grasp_force_N": 1.73}  # fmt: skip


def test_the_detumbling_line_names_the_controller_and_carries_units() -> None:
    capture = {**CLOSED, "post_capture": {"controller": "coordinated"},
               "detumble": {"detumble_time_s": 2.536, "peak_internal_force_N": 5.5e-5,
                            "peak_torque_after_Nm": 0.0017, "peak_base_angle_rad": 0.0535,
                            "run_momentum_change": 4.4e-11, "final_spin_fraction": 1e-7,
                            "final_base_rate_radps": 0.0046}}  # fmt: skip
    line = _detumble_line(capture)
    assert line.startswith("after the grasp (coordinated): spin under 1 % of the start's "
                           "after 2.54 s")  # fmt: skip
    assert "left turning at 0.0046 rad/s" in line
    assert "5.5e-05 N" in line and "0.0017 N m" in line and "0.0535 rad" in line
    assert "grasp closed at t = 6.720 s" in _capture_line(capture)


def test_a_target_still_spinning_at_the_end_says_how_much() -> None:
    figures = {"detumble_time_s": None, "final_spin_fraction": 0.0121,
               "peak_internal_force_N": 2.3, "peak_torque_after_Nm": 2.1,
               "peak_base_angle_rad": 0.008, "run_momentum_change": 7e-10}  # fmt: skip
    capture = {**CLOSED, "detumble": figures}
    line = _detumble_line(capture)
    assert "(the approach's controller)" in line
    assert "1.21 % of the start's at the end (never under 1 %)" in line
