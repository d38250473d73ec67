"""Median time of ``reduced_dynamics`` on the paper robot beside the bare Pinocchio calls.

Run: ``make bench`` (or ``python benchmarks/bench_model.py [--json FILE]``).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import timeit

import numpy as np
import pinocchio as pin

import dffsm


def median_us(fn, number: int, repeat: int) -> float:
    return statistics.median(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--number", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()

    robot = dffsm.load_robot("paper")
    rng = np.random.default_rng(0)
    q = robot.random_configuration(rng)
    dq = rng.standard_normal(robot.n)
    model, data = robot.model, robot.model.createData()
    nu = robot.zero_momentum_velocity(q, dq)
    lwa = pin.LOCAL_WORLD_ALIGNED
    f_a, f_b = robot.frame_ids

    def bare() -> None:
        # the Pinocchio work one reduced_dynamics call needs, nothing else
        pin.crba(model, data, q)
        pin.computeCoriolisMatrix(model, data, q, nu)
        pin.getFrameJacobian(model, data, f_a, lwa)
        pin.getFrameJacobian(model, data, f_b, lwa)
        pin.updateFramePlacement(model, data, f_a)
        pin.updateFramePlacement(model, data, f_b)

    figures = {
        "reduced_dynamics_us": median_us(
            lambda: robot.reduced_dynamics(q, dq), args.number, args.repeat
        ),
        "bare_pinocchio_us": median_us(bare, args.number, args.repeat),
        "crba_us": median_us(lambda: pin.crba(model, data, q), args.number, args.repeat),
        "coriolis_us": median_us(
            lambda: pin.computeCoriolisMatrix(model, data, q, nu), args.number, args.repeat
        ),
    }
    figures["ratio_to_bare"] = figures["reduced_dynamics_us"] / figures["bare_pinocchio_us"]
    figures["machine"] = f"{platform.machine()} {platform.processor() or ''}".strip()
    figures["pinocchio"] = pin.__version__
    figures["numpy"] = np.__version__
    print(f"reduced_dynamics (paper robot): {figures['reduced_dynamics_us']:.2f} us/call (median)")
    print(f"bare Pinocchio calls it makes:  {figures['bare_pinocchio_us']:.2f} us/call")
    print(
        f"  crba {figures['crba_us']:.2f} us, computeCoriolisMatrix {figures['coriolis_us']:.2f} us"
    )
    print(f"ratio to bare calls:            {figures['ratio_to_bare']:.2f}x")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(figures, fh, indent=2)


if __name__ == "__main__":
    main()
