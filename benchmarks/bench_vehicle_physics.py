"""Benchmark the vehicle-physics stand-in truth before and after a change, side by side.

Times, in one run and on the same machine state, two code trees (this checkout and
another one given by ``--before``, e.g. a checkout of the main branch):

  * steady 3-D truth per condition: ``AeroModel3D`` on the 1440-panel mesh of the rom
    study (60 x 24), jets on, over a space-filling design of the Table 6.1/6.2 envelope
    (``fsji_cases.envelope``), seconds per condition;
  * unsteady history: ``UnsteadyLoads(model).simulate`` of a 0.1 s history (dt 1e-4 s) on
    the 960-panel default mesh: the Sec. 8.2 coupled step and a k = 1 pitch + bending
    motion.

Each tree is timed with its own default model; this tree is also timed with the
viscous crossflow switched off (``crossflow=False``) to show what the crossflow costs,
and with the ``--incidence`` options given (default: ``cone-leeward-nose``). Prints wall
and CPU time and their ratios to the before tree (target: at most 1.5).

Run:  python benchmarks/bench_vehicle_physics.py --before /path/to/main/checkout
      [--samples 100] [--repeat 3] [--incidence cone-leeward-nose cone-nose]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

from _harness import run_worker  # benchmarks/ is the script's directory

ROOT = Path(__file__).resolve().parents[1]


def _best(fn, repeat):
    """Best wall time of ``repeat`` calls and the CPU time of that call (s)."""
    best, cpu = math.inf, math.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = time.perf_counter() - t0
        if wall < best:
            best, cpu = wall, time.process_time() - c0
    return best, cpu


def worker(samples, repeat, options):
    import numpy as np

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_unsteady import histories

    from fsji_cases.envelope import fsji_clustered_sample
    from fsji_cases.vehicle import BeamStructure, Vehicle
    from fsji_cases.vehicle.aero3d import AeroModel3D
    from fsji_cases.vehicle.unsteady import UnsteadyLoads

    veh = Vehicle.baseline()
    modes = BeamStructure(veh, config=1, f1_hz=25.0).modes(1)
    steady = AeroModel3D(veh, modes, n_x=60, n_phi=24, **options)
    call = getattr(steady, "loads_altitude", None) or steady.loads
    Z = fsji_clustered_sample(samples, optimization="maximin", random_state=3).inputs
    args = []
    for alt, mach, aoa, aos, tl, tt, *jets in Z:
        args.append(
            (
                (alt * 1e3, mach, math.radians(aoa), math.radians(aos)),
                {
                    "eta": modes.eta_for_tip_deflection(tl / 100.0, veh.length),
                    "eta_lat": modes.eta_for_tip_deflection(tt / 100.0, veh.length),
                    "jets": dict(
                        zip(("attitude", "divert", "divert_2"), np.asarray(jets) * 1e6, strict=True)
                    ),
                },
            )
        )

    def run_steady():
        for a, kw in args:
            try:
                call(*a, **kw)
            except ValueError:  # the old tree fails on a few samples (Prandtl-Meyer)
                pass

    run_steady()
    wall, cpu = _best(run_steady, repeat)
    out = {"steady_per_condition": (wall / len(args), cpu / len(args))}
    model = AeroModel3D(veh, BeamStructure(veh).modes(1), **options)
    sim = UnsteadyLoads(model)
    for name, u in histories(1e-4).items():
        sim.simulate(u)
        out[name] = _best(lambda u=u: sim.simulate(u), repeat)
    return out


def _run(root, samples, repeat, options):
    return run_worker(__file__, root, {"samples": samples, "repeat": repeat, "options": options})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", type=Path, help="root of the code tree to compare against")
    ap.add_argument("--samples", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--incidence",
        nargs="*",
        default=["cone-leeward-nose"],
        help="AeroModel3D incidence options of this tree timed beside its default",
    )
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        cfg = json.loads(a.worker)
        print(json.dumps(worker(cfg["samples"], cfg["repeat"], cfg["options"])))
        return
    print(f"load average: {os.getloadavg()}")
    runs = {}
    if a.before is not None:
        runs["before (its defaults)"] = _run(a.before.resolve(), a.samples, a.repeat, {})
    runs["after (defaults)"] = _run(ROOT, a.samples, a.repeat, {})
    runs["after, crossflow=False"] = _run(ROOT, a.samples, a.repeat, {"crossflow": False})
    for inc in a.incidence:
        runs[f"after, incidence={inc}"] = _run(ROOT, a.samples, a.repeat, {"incidence": inc})
    print(f"load average: {os.getloadavg()}")
    keys = list(next(iter(runs.values())))
    ref = runs.get("before (its defaults)")
    print("wall / CPU seconds (best of --repeat by wall time)")
    for k in keys:
        unit = "s/condition (1440 panels)" if k == "steady_per_condition" else "s (960 panels)"
        print(f"{k}  [{unit}]")
        for n, r in runs.items():
            line = f"  {n:40s} wall {r[k][0]:.4f}  CPU {r[k][1]:.4f}"
            if ref is not None:
                line += (
                    f"  | wall ratio to before {r[k][0] / ref[k][0]:.2f},"
                    f" CPU ratio {r[k][1] / ref[k][1]:.2f}"
                )
            print(line)


if __name__ == "__main__":
    main()
