"""Figures of the CFD study, drawn from the CSV tables of ``fsji_cases.studies.cfd``.

Every CFD curve is a 2-D planar or axisymmetric Euler solution (rhoCentralFoam)
on this project's grids, except the 3-D Euler of the body at incidence
(``fig_cfd_body3d.png``); none is the dissertation's 3-D RANS; the titles say so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from paper_figures._style import savefig, use_agg

#: axis labels of the grid-study coefficients and the multi-fidelity error metrics
_COEF_LABEL = {
    "C_axial": "axial force coefficient $C_A$",
    "C_normal": "normal force coefficient $C_N$",
}
_MF_METRICS = {
    "l2": "wall-pressure\nrelative $L_2$",
    "force_rel": "JI force,\nrelative",
    "moment_rel": "JI moment,\nrelative",
}
_MF_METHODS = {
    "cheap": "cheap model only",
    "kriging": "expensive-only POD-Kriging",
    "fused": "fused MF-POD",
}
_LABEL = "rhoCentralFoam, {kind}, this project's grid (not the dissertation's 3-D RANS)"


def _planar(out_dir: Path, surf: pd.DataFrame, profile: str, title: str, path: str):
    plt = use_agg()
    d = surf[(surf["group"] == "planar") & (surf["profile"] == profile)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.0), constrained_layout=True)
    from matplotlib.lines import Line2D

    styles = [("-", 1.6, "CFD", "p_ratio"), ("--", 1.0, "2-D shock-expansion", "p_se")]
    if profile == "ogive":
        styles.append((":", 1.2, "tangent wedge (panel kernel)", "p_tw"))
    for ax, side in zip(axes, ("windward", "leeward"), strict=True):
        sub = d[d["side"] == side]
        handles = []
        for i, (alpha, s) in enumerate(sub.groupby("alpha_deg")):
            col = f"C{i}"
            for ls, lw, _, column in styles:
                ax.plot(s["x"], s[column], ls, color=col, lw=lw)
            theta = s["theta_deg"].iloc[0]
            handles.append(
                Line2D([], [], color=col, lw=2, label=f"alpha {alpha:g} deg (LE {theta:.1f} deg)")
            )
        handles += [Line2D([], [], color="k", ls=ls, lw=lw, label=lab) for ls, lw, lab, _ in styles]
        ax.set_xlabel("x along the turned profile (m)")
        ax.set_ylabel(r"wall $p / p_\infty$ (-)")
        ax.set_title(f"{side} surface, Mach 3")
        ax.set_yscale("log")
        # outside the axes: inside, it hid the flat upper curves
        ax.legend(
            handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2
        )
    fig.suptitle(f"{title}\n" + _LABEL.format(kind="2-D planar Euler"), fontsize=9)
    return savefig(fig, out_dir / path)


def _grid(out_dir: Path, g: pd.DataFrame):
    plt = use_agg()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    h = 1.0 / g["n_x"].to_numpy()
    for ax, q in zip(axes, ("C_axial", "C_normal"), strict=True):
        ax.plot(h, g[q], "ko-", label="CFD, three grids")
        rich = g[f"{q}_richardson"].iloc[0]
        p = g[f"{q}_observed_order"].iloc[0]
        if np.isfinite(rich):
            ax.plot([0.0], [rich], "r*", ms=10, label=f"Richardson (observed order {p:.2f})")
        ax.axhline(
            g[f"{q}_shock_expansion"].iloc[0],
            color="tab:blue",
            ls="--",
            label="2-D shock-expansion",
        )
        ax.set_xlim(left=-0.0005)
        ax.set_xlabel(r"$1 / n_x$ ($n_x$: cells along the wall)")
        coef = _COEF_LABEL[q]
        ax.set_ylabel(f"{coef} (per unit span, $q_\\infty$ x chord)")
        ax.legend(fontsize=7)
    fig.suptitle(
        "Grid convergence: planar vehicle outline (ogive + cylinder), windward, "
        "alpha 0, Mach 3\n" + _LABEL.format(kind="2-D planar Euler"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_grid_convergence.png")


def _axisym(out_dir: Path, surf: pd.DataFrame, loads: pd.DataFrame):
    plt = use_agg()
    machs = sorted(surf["mach"].unique())
    fig, axes = plt.subplots(
        1, len(machs), figsize=(4.2 * len(machs), 4), constrained_layout=True, squeeze=False
    )
    for ax, m in zip(axes[0], machs, strict=True):
        s = surf[surf["mach"] == m]
        ax.plot(s["x"], s["p_ratio"], "k-", lw=1.6, label="CFD")
        ax.plot(s["x"], s["p_tw"], "--", color="tab:red", lw=1.0, label="tangent wedge (panel SE)")
        ax.plot(s["x"], s["p_tc"], ":", color="tab:blue", lw=1.2, label="tangent cone (panel)")
        row = loads[loads["mach"] == m].iloc[0]
        ax.text(
            0.35,
            0.93,
            f"$C_A$: CFD {row.CA_cfd:.4f}, wedge {row.CA_tangent_wedge:.4f}, "
            f"cone {row.CA_tangent_cone:.4f}",
            transform=ax.transAxes,
            fontsize=6.5,
        )
        ax.set_xlabel("body station x (m)")
        ax.set_ylabel(r"wall $p / p_\infty$ (-)")
        ax.set_title(f"Mach {m:g}, alpha 0")
        ax.legend(fontsize=7, loc="center right")
    fig.suptitle(
        "Baseline vehicle (ogive-cylinder-flare), alpha 0\n"
        + _LABEL.format(kind="axisymmetric Euler"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_axisymmetric_vehicle.png")


def _mf(out_dir: Path, preds: pd.DataFrame, ci: pd.DataFrame, errors: pd.DataFrame):
    plt = use_agg()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), constrained_layout=True)
    # the left-out case where fusion and expensive-only differ most, and the median one
    piv = errors.pivot_table(index="case", columns="method", values="l2")
    worst = int((piv["kriging"] - piv["fused"]).abs().idxmax())
    med = int((piv["fused"] - piv["fused"].median()).abs().idxmin())
    styles = {
        "cfd": ("k-", "CFD (left out)"),
        "cheap": ("C1:", "cheap: semi-empirical (2-D use)"),
        "kriging": ("C0--", "expensive-only POD-Kriging"),
        "fused": ("C3-", "fused MF-POD"),
    }
    for ax, case in zip(axes[:2], (med, worst), strict=True):
        row = errors[errors["case"] == case].iloc[0]
        for method, (st, label) in styles.items():
            d = preds[(preds["case"] == case) & (preds["method"] == method)]
            ax.plot(1e3 * d["x_rel"], d["p_ratio"], st, lw=1.3, label=label)
        ax.set_xlabel(r"$x - x_{jet}$ (mm)")
        ax.set_ylabel(r"wall $p / p_\infty$ (-)")
        ax.set_title(
            f"LOO case {case}: M {row.mach:.2f}, PR {row.pr:.2f}, slot {row.width_mm:.2f} mm",
            fontsize=8,
        )
        ax.legend(fontsize=6.5)
    ax = axes[2]
    metrics = list(dict.fromkeys(ci["metric"]))
    methods = list(dict.fromkeys(ci["method"]))
    w = 0.8 / len(methods)
    for j, m in enumerate(methods):
        d = ci[ci["method"] == m].set_index("metric").loc[metrics]
        pos = np.arange(len(metrics)) + j * w
        ax.bar(pos, d["median"], w, label=_MF_METHODS.get(m, m), color=f"C{j}")
        ax.errorbar(
            pos,
            d["median"],
            yerr=[d["median"] - d["lower"], d["upper"] - d["median"]],
            fmt="none",
            ecolor="k",
            capsize=3,
            lw=0.8,
        )
    ax.set_xticks(np.arange(len(metrics)) + 0.4 - w / 2, [_MF_METRICS.get(m, m) for m in metrics])
    ax.set_ylabel("median LOO error, 95 % bootstrap CI (-)")
    ax.set_yscale("log")
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi * (hi / lo) ** 0.35)  # head room: the legend goes above the bars
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.set_title(f"{errors['case'].nunique()} CFD cases, leave-one-out", fontsize=8)
    fig.suptitle(
        "Slot jet on a flat plate, multi-fidelity (Fig. 4.7 / Table 4.2 analog)\n"
        + _LABEL.format(kind="2-D planar laminar"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_slotjet_multifidelity.png")


# ------------------------------------------------------------------ Transient 1: step in incidence
_IND_STYLES = (("cfd", "-", 1.6, "CFD"), ("linear", "--", 1.0, "linear exact (Lomax/Chang)"))
_IND_STYLES += (("model", ":", 1.6, "local indicial model (UnsteadyLoads, default blend)"),)
#: The stations figure also draws the other composition of the model.
_IND_OPTION = (("effective", "-.", 0.8, "model, effective state (the former default)"),)


def _startup_s(row) -> float:
    """Chords travelled during the CFD's start-up (as in ``indicial_summary``)."""
    from fsji_cases.cfd import STARTUP_FRACTION

    m = float(row["mach"])
    return STARTUP_FRACTION * 0.95 * m / (m + 1.0)


def _indicial_lift(out_dir: Path, lift: pd.DataFrame, summary: pd.DataFrame):
    """c_n(s)/c_n(inf) for the Mach numbers (1 and 5 deg) and the M2 amplitudes."""
    plt = use_agg()
    from matplotlib.lines import Line2D

    n_base = int(summary["n_x"].mode().iloc[0])  # the shipped grid: the one most cases use
    base_cases = set(summary.loc[summary["n_x"] == n_base, "case"])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), constrained_layout=True)
    panels = [
        ("windward, step of 1 deg", [(m, 1.0) for m in sorted(summary["mach"].unique())]),
        ("windward, step of 5 deg", [(m, 5.0) for m in sorted(summary["mach"].unique())]),
        ("Mach 2, amplitude (leeward < 0)", [(2.0, a) for a in (-10.0, -5.0, 5.0, 10.0)]),
    ]
    for ax, (title, sel) in zip(axes, panels, strict=True):
        handles = []
        low = 1.0
        for i, (m, a) in enumerate(sel):
            row = summary[(summary["mach"] == m) & (summary["dalpha_deg"] == a)]
            row = row[row["case"].isin(base_cases)]
            if row.empty:
                continue
            d = lift[lift["case"] == row["case"].iloc[0]]
            col = f"C{i}"
            start = d["s"] < _startup_s(row.iloc[0])
            for k, ls, lw, _ in _IND_STYLES:
                ax.plot(d.loc[~start, "s"], d.loc[~start, f"cn_norm_{k}"], ls, color=col, lw=lw)
                low = min(low, float(d.loc[~start, f"cn_norm_{k}"].min()))
            # the CFD's numerical start-up (impulsive start on the first cells): thin
            ax.plot(
                d.loc[start, "s"], d.loc[start, "cn_norm_cfd"], "-", color=col, lw=0.5, alpha=0.5
            )
            ax.axvline(m / (m - 1.0), color=col, lw=0.6, alpha=0.6)
            label = f"M {m:g}" if title.startswith("windward") else f"{a:+g} deg"
            handles.append(Line2D([], [], color=col, lw=2, label=label))
        if title.startswith("Mach 2"):
            for _, row in summary[summary["n_x"] != n_base].iterrows():
                d = lift[lift["case"] == row["case"]]
                d = d[d["s"] >= _startup_s(row)]
                ax.plot(d["s"], d["cn_norm_cfd"], "-.", color="k", lw=0.9)
                handles.append(
                    Line2D(
                        [],
                        [],
                        color="k",
                        ls="-.",
                        lw=0.9,
                        label=f"CFD {row['dalpha_deg']:+g} deg, "
                        f"{int(row['n_x'])} cells (grid check)",
                    )
                )
        handles += [
            Line2D([], [], color="k", ls=ls, lw=lw, label=lab) for _, ls, lw, lab in _IND_STYLES
        ]
        handles.append(
            Line2D([], [], color="grey", lw=0.6, label="s = M/(M-1): linear theory settled")
        )
        ax.set_ylim(low - 0.1 * (1.0 - low), 1.0 + 0.15 * (1.0 - low))  # start-up spike clipped
        ax.set_xlabel("chords travelled s = U t / c")
        ax.set_ylabel(r"$c_n(s) / c_n(\mathrm{final})$ of the surface (-)")
        ax.set_title(title, fontsize=9)
        ax.legend(handles=handles, fontsize=6.5, loc="lower right")
    fig.suptitle(
        "Flat plate given a step in incidence at t = 0 (frame change): normal force of one surface"
        "\n" + _LABEL.format(kind="2-D planar Euler"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_indicial_lift.png")


def _indicial_stations(out_dir: Path, hist: pd.DataFrame, cases: pd.DataFrame):
    """p(t) at the stations, Mach 2: 5 and 10 deg windward and leeward."""
    plt = use_agg()
    from matplotlib.lines import Line2D

    from fsji_cases.cfd import RMS_MIN_STATION

    n_base = int(cases["n_x"].mode().iloc[0])  # the shipped grid: the one most cases use
    styles = _IND_STYLES + tuple(o for o in _IND_OPTION if f"p_{o[0]}" in hist.columns)
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.8), layout="constrained")
    handles = []
    for ax, a in zip(axes.ravel(), (5.0, -5.0, 10.0, -10.0), strict=True):
        c = cases[(cases["mach"] == 2.0) & (cases["dalpha_deg"] == a) & (cases["n_x"] == n_base)]
        if c.empty:
            ax.set_axis_off()
            continue
        d = hist[hist["case"] == c["case"].iloc[0]]
        handles = []
        d = d[d["station"] >= RMS_MIN_STATION]  # x/c = 0.1: in the table (LE-shock wiggles)
        for i, (st, s) in enumerate(d.groupby("station")):
            col = f"C{i}"
            for k, ls, lw, _ in styles:
                ax.plot(1e6 * s["time"], s[f"p_{k}"], ls, color=col, lw=lw)
            handles.append(Line2D([], [], color=col, lw=2, label=f"x/c = {st:g}"))
        handles += [Line2D([], [], color="k", ls=ls, lw=lw, label=lab) for _, ls, lw, lab in styles]
        side = "windward" if a > 0 else "leeward"
        ax.set_title(f"Mach 2, step of {a:+g} deg ({side})", fontsize=9)
        ax.set_xlabel(r"time since the step t ($\mu$s)")
        ax.set_ylabel(r"wall $p / p_\infty$ (-)")
    if handles:  # one legend for all panels, below them (inside, it hid curves)
        ncol = (len(handles) + 1) // 2
        fig.legend(handles=handles, fontsize=8, loc="outside lower center", ncol=ncol)
    fig.suptitle(
        "Flat plate given a step in incidence: wall pressure at stations (chord 0.1 m)"
        "\n" + _LABEL.format(kind="2-D planar Euler"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_indicial_stations.png")


def _slotjet_grid(out_dir: Path, grid: pd.DataFrame):
    """Wall p/p_inf of the slot jet on the three grids of the grid study."""
    from fsji_cases.studies.cfd import slotjet_grid_summary

    plt = use_agg()
    summary = slotjet_grid_summary(grid).set_index("n_x")
    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    for i, ((nx, ny), g) in enumerate(grid.groupby(["n_x", "n_y"], sort=True)):
        row = summary.loc[nx]
        ax.plot(
            1e3 * g["x_rel"],
            g["p_cfd"],
            color=f"C{i}",
            label=f"{nx} x {ny} cells: $x_s$ {row['x_s_mm']:.1f} mm, "
            f"$F_{{up}}$ {row['F_up']:.0f} N/m, $F_{{down}}$ {row['F_down']:.1f} N/m",
        )
    ax.axhline(1.3, color="0.6", lw=0.8, ls=":")
    ax.text(-54, 1.32, r"onset threshold $p/p_\infty$ = 1.3", fontsize=7, color="0.4")
    ax.set_xlabel(r"$x - x_{jet}$ (mm)")
    ax.set_ylabel(r"wall $p / p_\infty$ (-)")
    ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(
        "Slot jet, Mach 3, PR 5, slot 1 mm: grid study (8 flow-through times)\n"
        + _LABEL.format(kind="2-D planar laminar"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_slotjet_grid.png")


def draw(out_dir: str | Path) -> list[Path]:
    """Draw every CFD figure from the tables in ``out_dir``; returns the PNG paths."""
    out_dir = Path(out_dir)
    surf = pd.read_csv(out_dir / "cfd_planar_surface.csv")
    paths = [
        _planar(
            out_dir, surf, "wedge", "Planar 10-deg wedge at incidence", "fig_cfd_planar_wedge.png"
        ),
        _planar(
            out_dir,
            surf,
            "ogive",
            "Planar vehicle outline (tangent ogive + cylinder) at incidence",
            "fig_cfd_planar_ogive.png",
        ),
        _grid(out_dir, pd.read_csv(out_dir / "cfd_grid_convergence.csv")),
        _axisym(
            out_dir,
            pd.read_csv(out_dir / "cfd_axisym_surface.csv"),
            pd.read_csv(out_dir / "cfd_axisym_loads.csv"),
        ),
    ]
    if (out_dir / "cfd_mf_ci.csv").exists():
        paths.append(
            _mf(
                out_dir,
                pd.read_csv(out_dir / "cfd_mf_loo_profiles.csv"),
                pd.read_csv(out_dir / "cfd_mf_ci.csv"),
                pd.read_csv(out_dir / "cfd_mf_errors.csv"),
            )
        )
    if (out_dir / "cfd_slotjet_grid.csv").exists():
        paths.append(_slotjet_grid(out_dir, pd.read_csv(out_dir / "cfd_slotjet_grid.csv")))
    if (out_dir / "cfd_indicial_lift.csv").exists():  # Transient 1: step in incidence
        summary = pd.read_csv(out_dir / "cfd_indicial_summary.csv")
        paths.append(
            _indicial_lift(out_dir, pd.read_csv(out_dir / "cfd_indicial_lift.csv"), summary)
        )
        paths.append(
            _indicial_stations(
                out_dir,
                pd.read_csv(out_dir / "cfd_indicial_history.csv"),
                pd.read_csv(out_dir / "cfd_indicial_cases.csv"),
            )
        )
    paths += draw_jetswitch(out_dir)  # jet switched on / off, total-pressure jet BC
    paths += draw_body3d(out_dir)  # 3-D Euler, body at incidence
    return paths


# ------------------------------------------------------------------ jet switched on / off
def _switch_label(row) -> str:
    return f"Mach {row['mach']:.3g}, PR {row['pr']:.3g}, slot {1e3 * row['width']:.3g} mm"


def _switch_rows(cases: pd.DataFrame) -> pd.DataFrame:
    """Switch cases on the main grid (the grid check left out), design point, then on/off."""
    nx = cases["n_x"].min()
    c = cases[cases["n_x"] == nx].copy()
    c["order"] = c["switch"].map({"on": 0, "off": 1})
    return c.sort_values(["pr", "mach", "width", "order"])


def _jetswitch_xt(out_dir: Path, xt: pd.DataFrame, cases: pd.DataFrame):
    plt = use_agg()
    rows = _switch_rows(cases)
    fig, axes = plt.subplots(
        len(rows), 3, figsize=(12, 2.6 * len(rows) + 0.8), constrained_layout=True, squeeze=False
    )
    cols = (
        ("p_cfd", "CFD (2-D laminar)"),
        ("p_a", "(a) memory law on the CFD's end states"),
        ("p_b", "(b) full cheap model"),
    )
    from matplotlib.colors import TwoSlopeNorm

    norm = TwoSlopeNorm(vcenter=1.0, vmin=0.4, vmax=2.6)
    t_max = 0.5e-3  # s: the CFD's changes are over by then (record: cfd_jetswitch_xt.csv)
    mesh = None
    for i, (_, row) in enumerate(rows.iterrows()):
        d = xt[xt["case"] == row["case"]]
        th = np.sort(d["time"].unique())
        xh = np.sort(d["x_rel"].unique())
        for j, (col, title) in enumerate(cols):
            ax = axes[i, j]
            z = d.pivot(index="time", columns="x_rel", values=col).loc[th, xh].to_numpy()
            mesh = ax.pcolormesh(1e3 * xh, 1e3 * th, z, shading="nearest", cmap="RdBu_r", norm=norm)
            # log time: the models settle within ~0.05 ms, the CFD over ~0.5 ms
            ax.set_yscale("log")
            ax.set_ylim(1e3 * th[th > 0][0], 1e3 * min(t_max, th[-1]))
            change = np.abs(z - z[-1]).max(axis=1)  # largest distance to the final state
            blank = np.ptp(z[th > 0]) < 0.3  # nothing but the settled end state to see
            if blank and change[th > 0][0] < 0.1 * max(change[0], 1e-12):
                ax.text(
                    0.5,
                    0.5,
                    f"settled within the first saved step ({1e6 * th[th > 0][0]:.1f} $\\mu$s)",
                    transform=ax.transAxes,
                    ha="center",
                    fontsize=7,
                    bbox={"facecolor": "white", "edgecolor": "0.6", "alpha": 0.9},
                )
            ax.axvline(0.0, color="k", lw=0.6, ls=":")
            ax.set_title(f"{title}\n{_switch_label(row)}, jet {row['switch']}", fontsize=8)
            ax.set_xlabel(r"$x - x_{jet}$ (mm)")
            ax.set_ylabel("time after the switch (ms, log scale)")
    fig.colorbar(mesh, ax=axes, label=r"wall $p / p_\infty$ (-)", shrink=0.6)
    fig.suptitle(
        "Slot jet switched on and off: wall pressure maps\n"
        + _LABEL.format(kind="2-D planar laminar"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_jetswitch_xt.png")


def _jetswitch_forces(out_dir: Path, forces: pd.DataFrame, cases: pd.DataFrame):
    plt = use_agg()
    main = _switch_rows(cases)
    points = main.drop_duplicates(["mach", "pr", "width"])
    fig, axes = plt.subplots(
        len(points),
        2,
        figsize=(11, 3.6 * len(points) + 0.6),
        constrained_layout=True,
        squeeze=False,
    )
    styles = {"cfd": ("k", 1.6), "a": ("tab:blue", 1.2), "b": ("tab:red", 1.0)}
    names = {
        "cfd": "CFD",
        "a": "(a) memory law, CFD end states",
        "b": "(b) full cheap model",
    }
    for i, (_, pt) in enumerate(points.iterrows()):
        same = cases[
            (cases["mach"] == pt["mach"])
            & (cases["pr"] == pt["pr"])
            & (cases["width"] == pt["width"])
        ]
        for j, side in enumerate(("up", "down")):
            ax = axes[i, j]
            for _, row in same.iterrows():
                sign = 1.0 if row["switch"] == "on" else -1.0
                fine = row["n_x"] != pt["n_x"]
                srcs = ("cfd",) if fine else ("cfd", "a", "b")
                for src in srcs:
                    d = forces[(forces["case"] == row["case"]) & (forces["source"] == src)]
                    t = d["time"].to_numpy()
                    f = d[f"F_{side}"].to_numpy()
                    col, lw = styles[src]
                    if fine:
                        col, lw = "tab:green", 1.0
                    ls = "-" if row["switch"] == "on" else "--"
                    lab = f"{names[src]}, " + ("jet on" if sign > 0 else "jet off, inverted")
                    if fine:
                        lab = f"CFD fine grid {row['n_x']}x{row['n_y']}, jet on"
                    ax.plot(1e3 * t[1:], sign * (f[1:] - f[0]), ls, color=col, lw=lw, label=lab)
            ax.set_xscale("log")
            ax.set_xlabel("time after the switch (ms, log scale)")
            where = "ahead of the slot" if side == "up" else "behind the slot"
            ax.set_ylabel(f"change of JI force {where} (N/m)")
            ax.set_title(f"{_switch_label(pt)}: {where}", fontsize=8)
            ax.axhline(0.0, color="0.6", lw=0.5)
    handles, labels = {}, []
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    labels = list(handles)
    fig.legend([handles[k] for k in labels], labels, loc="outside lower center", ncol=3, fontsize=7)
    fig.suptitle(
        "Slot jet switched on and off: JI force per span since the switch\n"
        + _LABEL.format(kind="2-D planar laminar"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_jetswitch_forces.png")


def _jet_total(out_dir: Path, total: pd.DataFrame):
    plt = use_agg()
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    for _name, d in total.groupby("case", sort=False):
        r = d.iloc[0]
        ax.plot(1e3 * d["x_rel"], d["p_sonic"], "k-", lw=1.5, label="sonic exit (shipped case)")
        ax.plot(1e3 * d["x_rel"], d["p_total"], "C1--", lw=1.5, label="total-pressure jet inflow")
        ax.set_title(
            f"{_switch_label(r)}: mass flow total / sonic = "
            f"{r['mdot_total'] / r['mdot_sonic']:.3f}, exit Mach {r['exit_mach_total']:.2f}",
            fontsize=8,
        )
    ax.set_xlabel(r"$x - x_{jet}$ (mm)")
    ax.set_ylabel(r"wall $p / p_\infty$ (-)")
    ax.legend(fontsize=7)
    fig.suptitle(
        "Slot jet: OpenFOAM totalPressure / totalTemperature jet BC vs the sonic exit\n"
        + _LABEL.format(kind="2-D planar laminar"),
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_jet_total.png")


def draw_jetswitch(out_dir: str | Path) -> list[Path]:
    """Draw the jet-switch figures when their tables are in ``out_dir``; returns the paths."""
    out_dir = Path(out_dir)
    paths = []
    if (out_dir / "cfd_jetswitch_xt.csv").exists():
        cases = pd.read_csv(out_dir / "cfd_jetswitch_cases.csv")
        paths.append(_jetswitch_xt(out_dir, pd.read_csv(out_dir / "cfd_jetswitch_xt.csv"), cases))
        forces = pd.read_csv(out_dir / "cfd_jetswitch_forces.csv")
        paths.append(_jetswitch_forces(out_dir, forces, cases))
    tot = out_dir / "cfd_jetswitch_total.csv"
    if tot.exists() and tot.stat().st_size > 1:
        try:
            paths.append(_jet_total(out_dir, pd.read_csv(tot)))
        except pd.errors.EmptyDataError:
            pass
    return paths


# ------------------------------------------------------------------ 3-D Euler, body at incidence
_B3_MODELS = (
    ("model", "--", "panel model (default, with viscous crossflow)"),
    ("model_inviscid", "-.", "panel model (default), inviscid part"),
    ("tangent_cone", ":", "local-inclination tangent cone (former default), inviscid"),
)
_B3_TITLE = (
    "rhoCentralFoam, 3-D Euler (inviscid: no viscous crossflow separation), half-domain O-grid, "
    "this project's grid (not the dissertation's 3-D RANS)"
)


def _body3d(out_dir: Path, stations, sections, loads, cases):
    """Circumferential Cp at three stations, sectional normal force, C_N / C_m / C_A vs alpha."""
    plt = use_agg()
    from matplotlib.lines import Line2D

    conv = cases[cases["converged"].astype(bool)]
    coarse = conv.loc[conv.groupby("alpha_deg")["n_cells"].idxmin()]
    names = set(coarse["name"])
    labels = [m for m in _B3_MODELS if f"CN_{m[0]}" in loads.columns]
    alphas = sorted(coarse["alpha_deg"].unique())
    fig = plt.figure(figsize=(16, 8.6), constrained_layout=True)
    grid = fig.add_gridspec(2, 4)
    for k, (st, g) in enumerate(stations.groupby("station")):
        ax = fig.add_subplot(grid[0, k])
        for i, a in enumerate(alphas):
            d = g[(g["alpha_deg"] == a) & g["case"].isin(names)]
            if d.empty:
                continue
            ax.plot(d["phi_deg"], d["cp_cfd"], "-o", color=f"C{i}", ms=3, lw=1.6)
            for key, ls, _ in labels:
                ax.plot(d["phi_deg"], d[f"cp_{key}"], ls, color=f"C{i}", lw=1.0)
            fine = g[(g["alpha_deg"] == a) & ~g["case"].isin(names)]
            if not fine.empty:
                ax.plot(fine["phi_deg"], fine["cp_cfd"], "k-", lw=0.8)
        ax.set_xlabel("azimuth phi from the windward ray (deg)")
        ax.set_ylabel(r"$C_p = (p - p_\infty) / q_\infty$")
        ax.set_title(f"x/L = {st:g} (x = {g['x'].iloc[0]:.3f} m)", fontsize=9)
        ax.set_xticks([0, 45, 90, 135, 180])
    ax = fig.add_subplot(grid[1, :2])
    for i, a in enumerate(alphas):
        d = sections[(sections["alpha_deg"] == a) & sections["case"].isin(names)]
        for src, ls, lw in (
            ("cfd", "-", 1.6),
            ("model_inviscid", "-.", 1.0),
            ("tangent_cone", ":", 1.2),
        ):
            e = d[d["source"] == src]
            ax.plot(e["x"] / 3.0, e["dCN_dxi"], ls, color=f"C{i}", lw=lw)
    ax.set_xlabel("x / L")
    ax.set_ylabel(r"sectional normal force $dC_N / d(x/L)$")
    ax.set_title(
        "solid: CFD (coarse grid), dash-dot: panel model (default, inviscid part), dotted: "
        "local-inclination tangent cone, inviscid; colours: alpha as above",
        fontsize=8,
    )
    ld = loads[loads["case"].isin(names)].sort_values("alpha_deg")
    rest = conv[~conv["name"].isin(names)]
    for pos, k, lab in (
        (grid[1, 2], "CN", r"$C_N$"),
        (grid[1, 3], "Cm", r"$C_m$ (about x = 1.5 m, nose up > 0)"),
        (grid[0, 3], "CA", r"$C_A$ (forebody + flare, no base)"),
    ):
        ax = fig.add_subplot(pos)
        ax.plot(coarse["alpha_deg"], coarse[k], "ko-", lw=1.6, label="CFD (coarse grid)")
        if not rest.empty:
            ax.plot(rest["alpha_deg"], rest[k], "ks", mfc="none", ms=8, label="CFD (medium grid)")
        for key, ls, label in labels:
            ax.plot(ld["alpha_deg"], ld[f"{k}_{key}"], ls, color="k", lw=1.0, label=label)
        if f"{k}_slender_body" in ld.columns:
            ax.plot(
                ld["alpha_deg"],
                ld[f"{k}_slender_body"],
                "-",
                color="0.55",
                lw=2.5,
                alpha=0.6,
                label="slender-body potential",
            )
        ax.set_xlabel("angle of attack (deg)")
        ax.set_ylabel(lab)
        ax.set_xticks(alphas)
        if k != "CA":
            ax.axhline(0.0, color="0.7", lw=0.5)
    handles = [
        Line2D([], [], color=f"C{i}", lw=2, label=f"alpha {a:g} deg") for i, a in enumerate(alphas)
    ]
    handles += [
        Line2D([], [], color="k", marker="o", ms=3, lw=1.6, label="CFD, coarse grid"),
        Line2D([], [], color="k", lw=0.8, marker="s", mfc="none", label="CFD, medium grid"),
    ]
    handles += [Line2D([], [], color="k", ls=x, lw=1.0, label=t) for _, x, t in labels]
    handles.append(
        Line2D([], [], color="0.55", lw=2.5, alpha=0.6, label="slender-body potential (Jorgensen)")
    )
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=8)
    fig.suptitle(
        "Baseline body (ogive-cylinder-flare) at incidence, Mach 3: CFD vs panel model "
        "(colours: alpha; in the load panels black: CFD and models, grey: slender-body theory)\n"
        + _B3_TITLE,
        fontsize=9,
    )
    return savefig(fig, out_dir / "fig_cfd_body3d.png")


def draw_body3d(out_dir: str | Path) -> list[Path]:
    """Draw the 3-D body figure when its tables are in ``out_dir``; returns the paths."""
    out_dir = Path(out_dir)
    if not (out_dir / "cfd_body3d_loads.csv").exists():
        return []
    read = lambda n: pd.read_csv(out_dir / f"cfd_body3d_{n}.csv")  # noqa: E731
    try:
        tables = [read(n) for n in ("stations", "sections", "loads", "cases")]
    except pd.errors.EmptyDataError:  # no converged 3-D case (e.g. a quick rerun)
        return []
    return [] if tables[2].empty else [_body3d(out_dir, *tables)]
