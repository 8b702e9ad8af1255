"""Figures of the Ch. 5 / Sec. 8.2 sensitivity study, drawn from its saved CSV tables.

Reads ``step_responses.csv``, ``amplification.csv``, ``sweeps.csv`` and
``frequency.csv`` written by :mod:`fsji_cases.studies.sensitivity`. Every figure
says that its data come from the engineering-level unsteady model, not from the
dissertation's CFD.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from paper_figures._style import savefig, use_agg

__all__ = [
    "draw",
    "draw_all",
    "draw_ch5_steps",
    "draw_ch8_amplification",
    "draw_ch8_steps",
    "draw_frequency",
    "draw_sweeps",
]

STAND_IN = "engineering-level unsteady model (stand-in for FUN3D RANS, not CFD)"
_COEFF = {"CL_total": "lift coefficient $C_L$ (-)", "Cm_total": "pitch moment $C_m$ (-)"}
_TSTAR = r"nondimensional time $t\,a_\infty/L$ (-)"


def _resp(df, col):
    return df[col].to_numpy() - df[col].iloc[0]


def draw_ch5_steps(steps: pd.DataFrame, path: Path):
    """Double-step response against the linear approximation (Figs. 5.2-5.8 analogs)."""
    plt = use_agg()
    g = {c: d.reset_index(drop=True) for c, d in steps.groupby("case")}
    rows = [
        ("structure 2 x 0.5 % L (Fig. 5.2)", "ch5_structure_x2", [("ch5_structure_x1", 2)]),
        ("jet 2 x 500 kPa (Fig. 5.3)", "ch5_jet_x2", [("ch5_jet_x1", 2)]),
        ("angle of attack 2 x 5 deg (Fig. 5.4)", "ch5_alpha_x2", [("ch5_alpha_x1", 2)]),
        (
            "fluid-structure (Fig. 5.5)",
            "ch5_fluid-structure",
            [("ch5_alpha_x1", 1), ("ch5_structure_x1", 1)],
        ),
        ("fluid-jet (Fig. 5.6)", "ch5_fluid-jet", [("ch5_alpha_x1", 1), ("ch5_jet_x1", 1)]),
        (
            "structure-jet (Fig. 5.7)",
            "ch5_structure-jet",
            [("ch5_structure_x1", 1), ("ch5_jet_x1", 1)],
        ),
        (
            "fluid-structure-jet (Fig. 5.8)",
            "ch5_fluid-structure-jet",
            [("ch5_alpha_x1", 1), ("ch5_structure_x1", 1), ("ch5_jet_x1", 1)],
        ),
    ]
    fig, axes = plt.subplots(len(rows), 2, figsize=(10, 2.1 * len(rows)), layout="constrained")
    for r, (label, truth, parts) in enumerate(rows):
        d = g[truth]
        for c, col in enumerate(_COEFF):
            ax = axes[r, c]
            lin = sum(m * _resp(g[p], col) for p, m in parts)
            ax.plot(d["t_star"], _resp(d, col), "k-", label="model, simultaneous step")
            ax.plot(d["t_star"], lin, "C3--", label="linear approximation")
            ax.set_title(label, fontsize=9)
            ax.set_ylabel(r"$\Delta$" + _COEFF[col], fontsize=8)
            if r == len(rows) - 1:
                ax.set_xlabel(_TSTAR)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(
        "Table 5.3 step responses, finless vehicle, Mach 3, 70 kft\n" + STAND_IN, fontsize=10
    )
    savefig(fig, path)


def draw_ch8_steps(steps: pd.DataFrame, path: Path):
    """Finless vs finned responses to the Table 8.2 steps (Figs. 8.3-8.9 analogs)."""
    plt = use_agg()
    g = {c: d for c, d in steps.groupby("case")}
    cases = [
        ("fluid", "10 deg (Fig. 8.3)"),
        ("structure", "1 % L tip (Fig. 8.4)"),
        ("jet", "1 MPa (Fig. 8.6)"),
        ("fluid-jet", "10 deg + 1 MPa (Fig. 8.7)"),
        ("structure-jet", "1 % + 1 MPa (Fig. 8.8)"),
        ("fluid-structure-jet", "10 deg + 1 % + 1 MPa (Fig. 8.9)"),
    ]
    fig, axes = plt.subplots(len(cases), 2, figsize=(10, 2.1 * len(cases)), layout="constrained")
    for r, (case, label) in enumerate(cases):
        for c, col in enumerate(_COEFF):
            ax = axes[r, c]
            for veh, style, name in (("baseline", "k-", "finless"), ("finned", "C0--", "finned")):
                d = g[f"ch8_{veh}_{case}"]
                ax.plot(d["t_star"], d[col], style, label=name)
            ax.set_title(label, fontsize=9)
            ax.set_ylabel(_COEFF[col] + "\n(surface + thrust)", fontsize=8)
            if r == len(cases) - 1:
                ax.set_xlabel(_TSTAR)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Table 8.2 step responses, Mach 3, 70 kft\n" + STAND_IN, fontsize=10)
    savefig(fig, path)


def draw_ch8_amplification(amp: pd.DataFrame, path: Path):
    """JI amplification factors over time, (K - 1) in % (Figs. 8.6-8.9 analogs)."""
    plt = use_agg()
    cases = ["jet", "fluid-jet", "structure-jet", "fluid-structure-jet"]
    fig, axes = plt.subplots(len(cases), 2, figsize=(10, 2.2 * len(cases)), layout="constrained")
    for r, case in enumerate(cases):
        for c, coeff in enumerate(("CL", "Cm")):
            ax = axes[r, c]
            for veh, style, name in (("baseline", "k-", "finless"), ("finned", "C0--", "finned")):
                d = amp[(amp["vehicle"] == veh) & (amp["case"] == case)].iloc[1:]
                ax.plot(d["t_star"], (d[f"K_{coeff}"] - 1.0) * 100.0, style, label=name)
            ax.axhline(0.0, color="0.6", lw=0.8)
            ax.set_title(f"{case} step: {'lift' if coeff == 'CL' else 'pitch moment'}", fontsize=9)
            ax.set_ylabel("$K - 1$ (%)", fontsize=8)
            if r == len(cases) - 1:
                ax.set_xlabel(_TSTAR)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(
        "JI amplification factor over time, Eq. 1.1, Table 8.2 steps\n" + STAND_IN, fontsize=10
    )
    savefig(fig, path)


_SWEEP_LABEL = {
    "altitude": ("altitude", 1 / 304.8, "kft"),
    "mach": ("Mach", 1.0, ""),
    "alpha0": ("initial alpha", 1.0, "deg"),
    "jet0": ("initial jet p0", 1e-6, "MPa"),
}


def draw_sweeps(sweeps: pd.DataFrame, path: Path):
    """Table 5.6 sweeps of the alpha and jet step responses (Figs. 5.9-5.16 analogs)."""
    plt = use_agg()
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    cmap = plt.get_cmap("coolwarm")
    fig, axes = plt.subplots(4, 4, figsize=(14, 11), layout="constrained")
    for si, step in enumerate(("alpha", "jet")):
        for pi, param in enumerate(_SWEEP_LABEL):
            sub = sweeps[(sweeps["step"] == step) & (sweeps["sweep"] == param)]
            vals = sorted(sub["sweep_value"].unique())
            name, scale, unit = _SWEEP_LABEL[param]
            if not vals:
                for c in range(2):
                    ax = axes[pi, 2 * si + c]
                    ax.text(0.5, 0.5, f"no {name} sweep in this run", ha="center", va="center")
                    ax.set_axis_off()
                continue
            norm = Normalize(min(vals) * scale, max(vals) * scale)
            for c, col in enumerate(_COEFF):
                ax = axes[pi, 2 * si + c]
                for v in vals:
                    d = sub[sub["sweep_value"] == v]
                    ax.plot(d["t_star"], _resp(d, col), color=cmap(norm(v * scale)), lw=0.9)
                what = "8.8 deg alpha step" if step == "alpha" else "1.47 MPa jet step"
                ax.set_title(f"{what} vs {name}", fontsize=9)
                ax.set_ylabel(r"$\Delta$" + _COEFF[col], fontsize=8)
                if pi == 3:
                    ax.set_xlabel(_TSTAR, fontsize=8)
                if c == 1:
                    fig.colorbar(
                        ScalarMappable(norm=norm, cmap=cmap),
                        ax=ax,
                        label=f"{name} ({unit})" if unit else name,
                    )
    fig.suptitle(
        "Table 5.6 sweeps, finned vehicle (blue = low, red = high)\n" + STAND_IN, fontsize=10
    )
    savefig(fig, path)


def draw_frequency(freq: pd.DataFrame, path: Path):
    """Pitch, bending and jet-pulse histories at k = 0.01, 0.1, 1 (Figs. 5.17-5.21 analogs)."""
    plt = use_agg()
    ks = sorted(freq["k"].unique())
    inputs = ["pitch", "structure", "jet"]
    fig, axes = plt.subplots(
        len(ks), 6, figsize=(16, 2.6 * len(ks) + 1.0), layout="constrained", squeeze=False
    )
    for r, k in enumerate(ks):
        for i, what in enumerate(inputs):
            for c, col in enumerate(_COEFF):
                ax = axes[r, 2 * i + c]
                sel = (freq["k"] == k) & (freq["input"] == what)
                qs = freq[sel & ~freq["memory"].astype(bool)]
                mem = freq[sel & freq["memory"].astype(bool)]
                scale = np.abs(qs[col]).max() or 1.0
                ax.plot(qs["cycles"], qs[col] / scale, "k-", lw=0.9, label="quasi-steady")
                ax.plot(mem["cycles"], mem[col] / scale, "C3--", lw=0.9, label="memory")
                ax.set_title(f"{what}, k = {k:g}: {col.split('_')[0]}", fontsize=9)
                if c == 0:
                    ax.set_ylabel("normalized by max |quasi-steady|", fontsize=7)
                if r == len(ks) - 1:
                    ax.set_xlabel("cycles t / T (-)", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(
        "Frequency sweeps, finless vehicle, Mach 3, 70 kft (Eq. 5.1 reduced frequency)\n"
        + STAND_IN,
        fontsize=10,
    )
    savefig(fig, path)


def draw(out_dir) -> list[Path]:
    """Draw every figure of the study from the CSV files in ``out_dir`` (the protocol)."""
    out_dir = Path(out_dir)
    steps = pd.read_csv(out_dir / "step_responses.csv")
    paths = [
        out_dir / "fig_5_2_step_linearity.png",
        out_dir / "fig_8_3_step_responses.png",
        out_dir / "fig_8_6_amplification.png",
        out_dir / "fig_5_9_sweeps.png",
        out_dir / "fig_5_17_frequency.png",
    ]
    draw_ch5_steps(steps, paths[0])
    draw_ch8_steps(steps, paths[1])
    draw_ch8_amplification(pd.read_csv(out_dir / "amplification.csv"), paths[2])
    draw_sweeps(pd.read_csv(out_dir / "sweeps.csv"), paths[3])
    draw_frequency(pd.read_csv(out_dir / "frequency.csv"), paths[4])
    return paths


draw_all = draw
