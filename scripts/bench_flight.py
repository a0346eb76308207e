"""Benchmark: real-time factor of the vehicle alone (plant, motor lag, controller) in hover.

    python scripts/bench_flight.py [--vehicle palm|mini2|all] [--repeats 3]
        [--duration 10] [--time-step 0.01] [--rate 50] [--scene scenes/los_hall.yaml]

Prints simulated seconds per wall second (median and range over the repeats), the
simulation loop timed alone, pinned to one core, no real-time pacing.
"""

import argparse
import os
import statistics
import sys
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from aira_drake.scene.loading import load_scene
from aira_drake.vehicle.airframe import vehicle_params
from systems.plant.flight_controller import DEFAULT_CONTROLLER_RATE_HZ, MakeFlightDiagram
from systems.plant.quadrotor import DEFAULT_PLANT_TIME_STEP_S


def hover_realtime_factor(vehicle: str, duration_s: float, time_step_s: float,
                          rate_hz: float, scene=None) -> tuple[float, float]:
    """(real-time factor, final height error m) of one hover at 1 m."""
    diagram = MakeFlightDiagram(vehicle_params(vehicle), scene, time_step_s=time_step_s,
                                rate_hz=rate_hz)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(0.0)
    context = simulator.get_mutable_context()
    diagram.get_input_port(0).FixValue(context, np.zeros(4))
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration_s)
    wall = time.perf_counter() - start
    z = diagram.GetOutputPort("drone_state").Eval(context)[6]
    return duration_s / wall, z - 1.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--vehicle", default="all", help="palm | mini2 | all")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--duration", type=float, default=10.0, help="s simulated")
    parser.add_argument("--time-step", type=float, default=DEFAULT_PLANT_TIME_STEP_S)
    parser.add_argument("--rate", type=float, default=DEFAULT_CONTROLLER_RATE_HZ)
    parser.add_argument("--scene", help="a scene file (default: no room, ground only)")
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    vehicles = ["palm", "mini2"] if args.vehicle == "all" else [args.vehicle]
    scene = load_scene(args.scene) if args.scene else None
    for v in vehicles:
        runs = [hover_realtime_factor(v, args.duration, args.time_step, args.rate, scene)
                for _ in range(args.repeats)]
        f = [r[0] for r in runs]
        print(f"{v}: {statistics.median(f):.0f}x real time (median of {args.repeats}, "
              f"range {min(f):.0f}-{max(f):.0f}); plant step {args.time_step * 1e3:g} ms, "
              f"controller {args.rate:g} Hz; height error after {args.duration:g} s: "
              f"{runs[-1][1] * 1e3:+.2f} mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
