"""Compare incidence treatments of the body of revolution against the shipped 3-D Euler.

Not a timing benchmark: one table of candidate treatments of ``AeroModel3D`` (inviscid,
``crossflow=False``, unless the label says so) against the project's shipped
rhoCentralFoam 3-D Euler solutions of the baseline body at Mach 3, alpha 5 / 10 / 20
deg (coarse grid), regenerated from the shipped data each run:

* C_N, C_m (about x = 1.5 m), C_A, and their relative differences;
* the split of C_N into nose (x < 0.39 m), cylinder and flare (x > 2.40 m);
* the RMS over phi of the circumferential Cp at x/L = 0.065, 0.5, 0.9;
* the axial force of nose and flare split into windward and leeward halves (where the
  candidates' C_A error comes from);

then C_N of the pointed ogive-cylinder (L/D 23) against Jorgensen's body-alone
correlation (NASA TR R-474) at Mach 2 and 3, where the viscous crossflow is on
(Euler cannot check that term: it has no boundary layer), and the static margin
(Eq. 7.2) of the baseline and finned vehicle at Mach 2 / 3 / 4, alpha 0 / 10 deg, with
the inviscid part beside the Euler's own -C_m / C_N.

Run:  python benchmarks/bench_body_incidence.py
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd

CANDIDATES = {
    # label: (AeroModel3D options, description)
    "local_tw": (
        dict(incidence="local-inclination", windward="shock-expansion"),
        "local inclination, tangent wedge (2-D model, dissertation Sec. 2.1)",
    ),
    "local_tc": (
        dict(incidence="local-inclination"),
        "local inclination, tangent cone (the stand-in's former default)",
    ),
    "local_tc_leeN": (
        dict(incidence="local-inclination", leeward="newtonian"),
        "local inclination, tangent cone, leeward at p_inf",
    ),
    "newtonian": (
        dict(incidence="local-inclination", windward="newtonian", leeward="newtonian"),
        "modified Newtonian both sides",
    ),
    "slender": (dict(incidence="slender-body"), "tangent cone at body slope + slender-body"),
    "newt_inc": (dict(), "tangent cone at body slope + Newtonian increment (default)"),
    "cone_lee_nose": (
        dict(incidence="cone-leeward-nose"),
        "default, nose leeward at the tangent cone of its local inclination",
    ),
    "cone_lee": (
        dict(incidence="cone-leeward"),
        "default, nose and flare leeward at the tangent cone of the local inclination",
    ),
    "cone_nose": (
        dict(incidence="cone-nose"),
        "default, nose both sides at the tangent cone of the local inclination",
    ),
}


def euler_table():
    from fsji_cases.cfd._body3d import load_body3d, model_comparison
    from fsji_cases.vehicle import Vehicle
    from fsji_cases.vehicle.aero3d import AeroModel3D

    v = Vehicle.baseline()
    models = {k: AeroModel3D(v, crossflow=False, **o) for k, (o, _) in CANDIDATES.items()}
    raw = load_body3d()
    cases = raw["body3d_cases"]
    coarse = cases.sort_values("n_cells").groupby("alpha_deg").head(1)
    out = model_comparison(raw["body3d_surface"], coarse, models)
    loads = out["body3d_loads"].set_index("alpha_deg").sort_index()
    rows = []
    for k in ("CN", "Cm", "CA"):
        for a, r in loads.iterrows():
            row = {"quantity": k, "alpha_deg": a, "cfd": r[f"{k}_cfd"]}
            row.update({lab: r[f"{k}_{lab}"] for lab in CANDIDATES})
            rows.append(row)
    sec = out["body3d_sections"]
    for a, g in sec.groupby("alpha_deg"):
        parts = {}
        for src, h in g.groupby("source"):
            h = h.sort_values("x")
            n, c = np.interp([0.39, 2.40], h["x"], h["CN_cum"])
            parts[src] = (n, c - n, h["CN_cum"].iloc[-1] - c)
        for i, name in enumerate(("CN nose", "CN cylinder", "CN flare")):
            row = {"quantity": name, "alpha_deg": a, "cfd": parts["cfd"][i]}
            row.update({lab: parts[lab][i] for lab in CANDIDATES})
            rows.append(row)
    st = out["body3d_stations"]
    for (a, s), g in st.groupby(["alpha_deg", "station"]):
        row = {"quantity": f"Cp RMS x/L={s:g}", "alpha_deg": a, "cfd": 0.0}
        for lab in CANDIDATES:
            row[lab] = float(np.sqrt(np.mean((g[f"cp_{lab}"] - g["cp_cfd"]) ** 2)))
        rows.append(row)
    return pd.DataFrame(rows)


#: Candidates of the axial-force split (the former default and the Newtonian family).
SPLIT_CANDIDATES = ("local_tc", "newt_inc", "cone_lee_nose", "cone_lee", "cone_nose")


def axial_split_table():
    """C_A of nose (x < 0.39 m) and flare (x > 2.40 m), windward (|phi| < 90 deg) / leeward.

    From the Euler wall faces and from each candidate's panels (inviscid), both aft of the
    Euler's cut tip (x > 0.02 m); the cylinder carries no axial pressure force.
    """
    from fsji_cases.cfd._body3d import load_body3d
    from fsji_cases.vehicle import Vehicle
    from fsji_cases.vehicle.aero3d import AeroModel3D

    v = Vehicle.baseline()
    models = {k: AeroModel3D(v, crossflow=False, **CANDIDATES[k][0]) for k in SPLIT_CANDIDATES}
    raw = load_body3d()
    cases = raw["body3d_cases"]
    surf = raw["body3d_surface"]
    coarse = cases.sort_values("n_cells").groupby("alpha_deg").head(1)

    def split(x, phi_deg, ca):
        sec = np.where(x < 0.39, "nose", np.where(x > 2.40, "flare", "cylinder"))
        side = np.where(np.abs(phi_deg) < 90.0, "windward", "leeward")
        d = pd.DataFrame({"sec": sec, "side": side, "CA": ca})
        return d[d["sec"] != "cylinder"].groupby(["sec", "side"])["CA"].sum()

    rows = []
    for _, c in coarse.sort_values("alpha_deg").iterrows():
        st = json.loads(c["settings"])
        mach, p_inf = float(c["mach"]), float(st["p_inf"])
        q = 0.5 * float(st["gamma"]) * mach**2
        w = surf[surf["case"] == c["name"]]
        parts = {
            "cfd": split(w["x"], w["phi_deg"], 2.0 * (w["p_ratio"] - 1.0) * w["Ax"] / (q * v.s_ref))
        }
        for k, m in models.items():
            ld = m.loads_at(mach, p_inf, float(st["T_inf"]), math.radians(float(c["alpha_deg"])))
            me = m.mesh_
            keep = (me.component == "body") & (me.x >= float(c["x_tip"]))
            fx = -(ld.panel_pressure - p_inf) * me.areas * me.normals[:, 0] / (q * p_inf * v.s_ref)
            phi = np.degrees(np.abs(np.mod(me.phi + math.pi, 2 * math.pi) - math.pi))
            parts[k] = split(me.x[keep], phi[keep], fx[keep])
        for key in parts["cfd"].index:
            row = {"alpha_deg": c["alpha_deg"], "section": f"CA {key[0]} {key[1]}"}
            row.update({k: float(s.loc[key]) for k, s in parts.items()})
            rows.append(row)
    return pd.DataFrame(rows)


def jorgensen_table():
    from fsji_cases.vehicle.aero3d import AeroModel3D
    from fsji_cases.vehicle.crossflow import jorgensen_normal_force
    from fsji_cases.vehicle.geometry import Vehicle

    og = Vehicle._make("ogive", flare=False, fins=())
    p, t = 4500.0, 217.0
    models = {k: AeroModel3D(og, **o) for k, (o, _) in CANDIDATES.items()}
    models["newt_inc_no_xf"] = AeroModel3D(og, crossflow=False)
    m0 = models["newt_inc"]
    nb = m0._n_body
    ap = float(np.sum(m0.mesh.areas[:nb] * np.abs(np.repeat(m0._ring_b, m0.n_phi)))) / math.pi
    ab = math.pi * og.radius_body**2
    rows = []
    for mach in (2.0, 3.0):
        da = 1e-4
        row = {"mach": mach, "alpha_deg": "slope/SBT"}
        for k, m in models.items():
            row[k] = (m.loads(mach, p, t, da).CN - m.loads(mach, p, t, -da).CN) / (
                2 * da * 2 * ab / og.s_ref
            )
        rows.append(row)
        for deg in (5.0, 10.0, 20.0):
            a = math.radians(deg)
            jg = float(jorgensen_normal_force(a, mach, ab, ap, og.s_ref, og.length / og.diameter))
            row = {"mach": mach, "alpha_deg": deg, "jorgensen": jg}
            row.update({k: m.loads(mach, p, t, a).CN / jg for k, m in models.items()})
            rows.append(row)
    return pd.DataFrame(rows)


#: Candidates of the static-margin table (the former default and the Newtonian family).
MARGIN_CANDIDATES = ("local_tc", "newt_inc", "cone_lee_nose", "cone_lee", "cone_nose")


def static_margin_table():
    """Static margin (Eq. 7.2, % of L about the c.g.) of the 3-D stand-in, viscous crossflow on.

    Baseline and finned vehicle, 21.3 km, Mach 2 / 3 / 4, alpha 0 / 10 deg, per candidate
    (alpha 0: the neutral point, the limit of x_cp); then the inviscid part at the Euler's
    conditions (Mach 3, alpha 5 / 10 / 20 deg) beside the Euler's own -C_m / C_N about the
    same point.
    """
    from fsji_cases.cfd._body3d import load_body3d
    from fsji_cases.vehicle import Vehicle
    from fsji_cases.vehicle.aero import static_margin
    from fsji_cases.vehicle.aero3d import AeroModel3D
    from fsji_cases.vehicle.atmosphere import atmosphere

    atm = atmosphere(21300.0)
    p, t = float(atm.pressure), float(atm.temperature)
    rows = []
    for name in ("baseline", "finned"):
        v = getattr(Vehicle, name)()
        models = {k: AeroModel3D(v, **CANDIDATES[k][0]) for k in MARGIN_CANDIDATES}
        for mach in (2.0, 3.0, 4.0):
            for deg in (0.0, 10.0):
                row = {"vehicle": name, "mach": mach, "alpha_deg": deg}
                for k, m in models.items():
                    sm = static_margin(m, mach, p, t, math.radians(deg))
                    row[k] = 100.0 * sm["static_margin"]
                rows.append(row)
    raw = load_body3d()
    cases = raw["body3d_cases"]
    coarse = cases.sort_values("n_cells").groupby("alpha_deg").head(1)
    v = Vehicle.baseline()
    inviscid = {k: AeroModel3D(v, crossflow=False, **CANDIDATES[k][0]) for k in MARGIN_CANDIDATES}
    for _, c in coarse.sort_values("alpha_deg").iterrows():
        row = {"vehicle": "baseline, inviscid", "mach": c["mach"], "alpha_deg": c["alpha_deg"]}
        row["euler"] = -100.0 * c["Cm"] / c["CN"]  # about x_ref_moment = the c.g.
        for k, m in inviscid.items():
            ld = m.loads(float(c["mach"]), p, t, math.radians(float(c["alpha_deg"])))
            row[k] = -100.0 * ld.Cm / ld.CN
        rows.append(row)
    return pd.DataFrame(rows)


def main():
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 30)
    print("Candidates:")
    for k, (_, d) in CANDIDATES.items():
        print(f"  {k:14s} {d}")
    print("\nBaseline body, Mach 3, 3-D Euler (coarse grid) vs inviscid candidates:")
    print(euler_table().to_string(index=False, float_format=lambda x: f"{x:.4f}"))
    print("\nAxial force split, Mach 3 (x > 0.02 m), 3-D Euler vs inviscid candidates:")
    print(axial_split_table().to_string(index=False, float_format=lambda x: f"{x:.5f}"))
    print(
        "\nOgive-cylinder L/D 23, viscous crossflow on (newt_inc_no_xf: off): C_N / Jorgensen;"
        " first row per Mach: small-incidence slope / slender-body theory (2 A_b/S_ref)"
    )
    print(jorgensen_table().to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    print(
        "\nStatic margin (Eq. 7.2), % of L about the c.g., 21.3 km, viscous crossflow on "
        "(alpha 0: neutral point); last rows: inviscid part vs the 3-D Euler's -C_m/C_N"
    )
    print(static_margin_table().to_string(index=False, float_format=lambda x: f"{x:.1f}"))


if __name__ == "__main__":
    main()
