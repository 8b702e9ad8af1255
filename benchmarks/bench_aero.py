"""Benchmark AeroModel.loads(): time per call vs panel count, against peers run side by side.

Peers, measured in the same run:
  * "exact"  -- our own per-panel reference path (``tabulated=False``: closed-form
    oblique shock, Newton-inverted Prandtl-Meyer, per panel, vectorized);
  * "pygasflow loop" -- the same shock-expansion panel method written the way a user
    of the maintained library would write it: one pygasflow call per panel.

Run:  python benchmarks/bench_aero.py [--repeat 7] [--number 200]
Prints the machine load average: the numbers are only comparable within one run.
"""

from __future__ import annotations

import argparse
import math
import os
import timeit
import warnings

import numpy as np

from fsji_cases.vehicle import AeroModel, BeamStructure, Vehicle, atmosphere


def _time(fn, number, repeat):
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def pygasflow_panel_pressures(mesh, mach, alpha):
    """Per-panel shock-expansion pressures (p/p_inf) with one pygasflow call per panel."""
    import pygasflow as pg
    from pygasflow import isentropic as ise

    v = np.array([math.cos(alpha), 0.0, math.sin(alpha)])
    out = np.empty(mesh.n_panels)
    nu_inf = float(ise.prandtl_meyer_angle(mach))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i, n in enumerate(mesh.normals):
            d = math.degrees(math.asin(max(-1.0, min(1.0, -float(v @ n)))))
            if d > 1e-9:
                try:
                    out[i] = float(pg.shockwave_solver("mu", mach, "theta", d, to_dict=True)["pr"])
                except ValueError:  # detached
                    out[i] = float(pg.shockwave_solver("mu", mach, to_dict=True)["pr"])
            elif d < -1e-9:
                m2 = float(ise.m_from_prandtl_meyer_angle(min(nu_inf - d, 130.4)))
                out[i] = float(ise.pressure_ratio(m2) / ise.pressure_ratio(mach))
            else:
                out[i] = 1.0
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--number", type=int, default=200)
    args = ap.parse_args()
    atm = atmosphere(21300.0)
    p, T = atm.pressure, atm.temperature
    veh = Vehicle.baseline()
    modes = BeamStructure(veh).modes(3)
    eta = modes.eta_for_tip_deflection(0.01, veh.length)
    etad = np.array([0.5, 0.1, 0.05])
    print(f"load average (1, 5, 15 min): {os.getloadavg()}")
    print(
        f"{'panels':>7} {'rigid us':>9} {'elastic+piston us':>18} {'exact path us':>14} "
        f"{'exact/ours':>10}"
    )
    ref = None
    for n_x, n_phi in [(30, 8), (60, 16), (50, 24), (120, 16), (120, 32)]:
        fast = AeroModel(veh, modes, n_x=n_x, n_phi=n_phi)
        exact = AeroModel(veh, modes, n_x=n_x, n_phi=n_phi, tabulated=False)
        fast.loads(3.0, p, T, 0.1, 0.2, eta, etad)  # build the table rows
        t_rigid = _time(lambda a=fast: a.loads(3.0, p, T, 0.1), args.number, args.repeat)
        t_full = _time(
            lambda a=fast: a.loads(3.0, p, T, 0.1, 0.2, eta, etad), args.number, args.repeat
        )
        t_exact = _time(
            lambda a=exact: a.loads(3.0, p, T, 0.1, 0.2, eta, etad), args.number, args.repeat
        )
        n = fast.mesh.n_panels
        print(
            f"{n:7d} {t_rigid * 1e6:9.1f} {t_full * 1e6:18.1f} {t_exact * 1e6:14.1f} "
            f"{t_exact / t_full:10.2f}"
        )
        if (n_x, n_phi) == (60, 16):
            ref = t_full
    # pygasflow per-panel loop on the 960-panel mesh (steady pressures only)
    mesh = AeroModel(veh, n_x=60, n_phi=16).mesh
    t_pg = _time(lambda: pygasflow_panel_pressures(mesh, 3.0, 0.1), 1, 2)
    ours = AeroModel(veh, n_x=60, n_phi=16)
    pr_ours = ours.loads(3.0, p, T, 0.1).panel_pressure / p
    pr_pg = pygasflow_panel_pressures(mesh, 3.0, 0.1)
    print(
        f"pygasflow per-panel loop, 960 panels, steady only: {t_pg * 1e3:.1f} ms per call; "
        f"ours (elastic + piston) {ref * 1e6:.1f} us -> ratio {t_pg / ref:.0f}x; "
        f"max |p/p_inf difference| {np.max(np.abs(pr_ours - pr_pg)):.2e}"
    )
    for dt in (1e-3, 2e-3):
        calls = 4 / dt
        print(
            f"flight reference (960 panels, 3 modes): RK4 at dt = {dt:g} s needs "
            f"{calls:.0f} loads calls per simulated second = {calls * ref:.2f} s of aero "
            f"-> aero-only real-time factor {1.0 / (calls * ref):.1f}x"
        )


if __name__ == "__main__":
    main()
