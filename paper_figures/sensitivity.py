"""Figures of the Ch. 5 / Sec. 8.2 sensitivity study, drawn from its saved CSV tables.

Reads ``step_responses.csv``, ``amplification.csv``, ``sweeps.csv``,
``frequency.csv`` and ``fig_5_20_21_jet_pulse_overlay.csv`` written by
:mod:`fsji_cases.studies.sensitivity`. Every figure title carries the
dissertation's figure numbers and says that its data come from the
engineering-level unsteady model, not from the dissertation's CFD. Sizes are
chosen for print: two-column figures 7.5 in wide, four-column ones 10 in
(landscape page), 7-8 pt text.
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
    "draw_jet_pulse_overlay",
    "draw_sweeps",
]

STAND_IN = "Data: engineering-level unsteady model (stand-in for FUN3D RANS), not CFD"
#: Print-size text (points).
_RC = {
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "figure.titlesize": 9,
}
_COEFF = {"CL_total": "$C_L$", "Cm_total": "$C_m$"}
_TSTAR = r"time $t\,a_\infty/L$ (-)"

#: File names written by :func:`draw` (the dissertation numbers are in the names).
FIGURES = {
    "ch5_steps": "fig_5_2_8_step_linearity.png",
    "ch8_steps": "fig_8_3_9_step_responses.png",
    "ch8_amplification": "fig_8_6_9_amplification.png",
    "sweeps": "fig_5_9_16_sweeps.png",
    "frequency": "fig_5_17_19_frequency.png",
    "jet_pulse_overlay": "fig_5_20_21_jet_pulse_overlay.png",
}


def _resp(df, col):
    return df[col].to_numpy() - df[col].iloc[0]


def _title(fig, numbers: str, what: str) -> None:
    fig.suptitle(f"Dissertation {numbers}: {what}\n{STAND_IN}")


def _no_data(ax, sentence: str) -> None:
    ax.text(0.5, 0.5, sentence, ha="center", va="center", wrap=True, transform=ax.transAxes)
    ax.set_axis_off()


def _top_legend(fig, ax, ncols: int = 3) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=ncols, frameon=False)


def draw_ch5_steps(steps: pd.DataFrame, path: Path):
    """Double and coupled steps against their linear approximation (Figs. 5.2-5.8)."""
    plt = use_agg()
    g = {c: d.reset_index(drop=True) for c, d in steps.groupby("case")}
    rows = [
        ("Fig. 5.2", "bending 2 x 0.5 % L", "ch5_structure_x2", [("ch5_structure_x1", 2)]),
        ("Fig. 5.3", "jet 2 x 500 kPa", "ch5_jet_x2", [("ch5_jet_x1", 2)]),
        ("Fig. 5.4", "alpha 2 x 5 deg", "ch5_alpha_x2", [("ch5_alpha_x1", 2)]),
        (
            "Fig. 5.5",
            "alpha 5 deg + bending 0.5 % L",
            "ch5_fluid-structure",
            [("ch5_alpha_x1", 1), ("ch5_structure_x1", 1)],
        ),
        (
            "Fig. 5.6",
            "alpha 5 deg + jet 500 kPa",
            "ch5_fluid-jet",
            [("ch5_alpha_x1", 1), ("ch5_jet_x1", 1)],
        ),
        (
            "Fig. 5.7",
            "bending 0.5 % L + jet 500 kPa",
            "ch5_structure-jet",
            [("ch5_structure_x1", 1), ("ch5_jet_x1", 1)],
        ),
        (
            "Fig. 5.8",
            "alpha + bending + jet",
            "ch5_fluid-structure-jet",
            [("ch5_alpha_x1", 1), ("ch5_structure_x1", 1), ("ch5_jet_x1", 1)],
        ),
    ]
    with plt.rc_context(_RC):
        fig, axes = plt.subplots(len(rows), 2, figsize=(7.5, 11.0), layout="constrained")
        for r, (num, label, truth, parts) in enumerate(rows):
            for c, col in enumerate(_COEFF):
                ax = axes[r, c]
                if truth not in g or any(p not in g for p, _ in parts):
                    _no_data(ax, f"{num}: case {truth} not in step_responses.csv")
                    continue
                d = g[truth]
                lin = sum(m * _resp(g[p], col) for p, m in parts)
                ax.plot(d["t_star"], _resp(d, col), "k-", label="model: double / coupled step")
                ax.plot(
                    d["t_star"], lin, "C3--", label="linear approximation (sum of single steps)"
                )
                ax.set_title(f"{num}, {label}: {'lift' if c == 0 else 'pitch moment'}")
                ax.set_ylabel(r"$\Delta$" + _COEFF[col] + " (-)")
                if r == len(rows) - 1:
                    ax.set_xlabel(_TSTAR)
        _top_legend(fig, axes[0, 0], ncols=2)
        _title(
            fig,
            "Figs. 5.2-5.8",
            "Table 5.3 steps vs linear approximation, finless, Mach 3, 70 kft\n"
            r"($\Delta$ = change from the initial state, surface + jet thrust)",
        )
        savefig(fig, path)


_CH8_CASES = [
    ("fluid", "Fig. 8.3", "alpha 10 deg"),
    ("structure", "Fig. 8.4", "tip 1 % L"),
    ("jet", "Fig. 8.6", "jet 1 MPa"),
    ("fluid-jet", "Fig. 8.7", "10 deg + 1 MPa"),
    ("structure-jet", "Fig. 8.8", "1 % L + 1 MPa"),
    ("fluid-structure-jet", "Fig. 8.9", "10 deg + 1 % L + 1 MPa"),
]
_VEHICLES = (("baseline", "k-", "finless (advanced concept)"), ("finned", "C0--", "finned"))


def draw_ch8_steps(steps: pd.DataFrame, path: Path):
    """Finless vs finned responses to the Table 8.2 steps (Figs. 8.3-8.9)."""
    plt = use_agg()
    g = {c: d for c, d in steps.groupby("case")}
    with plt.rc_context(_RC):
        fig, axes = plt.subplots(len(_CH8_CASES), 2, figsize=(7.5, 9.5), layout="constrained")
        for r, (case, num, label) in enumerate(_CH8_CASES):
            for c, col in enumerate(_COEFF):
                ax = axes[r, c]
                for veh, style, name in _VEHICLES:
                    d = g.get(f"ch8_{veh}_{case}")
                    if d is not None:
                        ax.plot(d["t_star"], d[col], style, label=name)
                if not ax.lines:
                    _no_data(ax, f"{num}: no ch8 {case} case in step_responses.csv")
                    continue
                ax.set_title(f"{num}, {label}: {'lift' if c == 0 else 'pitch moment'}")
                ax.set_ylabel(_COEFF[col] + " (-)")
                if r == len(_CH8_CASES) - 1:
                    ax.set_xlabel(_TSTAR)
        _top_legend(fig, axes[0, 0], ncols=2)
        _title(
            fig,
            "Figs. 8.3-8.9",
            "Table 8.2 step responses, Mach 3, 70 kft (surface + jet thrust)\n"
            "(Fig. 8.5, Mach contours of the finned jet interaction, is not a load history)",
        )
        savefig(fig, path)


def draw_ch8_amplification(amp: pd.DataFrame, path: Path):
    """JI amplification factors over time, (K - 1) in % (Figs. 8.6-8.9)."""
    plt = use_agg()
    cases = [c for c in _CH8_CASES if "jet" in c[0]]
    with plt.rc_context(_RC):
        fig, axes = plt.subplots(len(cases), 2, figsize=(7.5, 7.0), layout="constrained")
        for r, (case, num, label) in enumerate(cases):
            for c, coeff in enumerate(("CL", "Cm")):
                ax = axes[r, c]
                for veh, style, name in _VEHICLES:
                    d = amp[(amp["vehicle"] == veh) & (amp["case"] == case)].iloc[1:]
                    if len(d):
                        ax.plot(d["t_star"], (d[f"K_{coeff}"] - 1.0) * 100.0, style, label=name)
                if not ax.lines:
                    _no_data(ax, f"{num}: no {case} rows in amplification.csv")
                    continue
                ax.axhline(0.0, color="0.6", lw=0.8)
                ax.set_title(f"{num}, {label}: {'lift' if coeff == 'CL' else 'pitch moment'}")
                ax.set_ylabel(f"$K_{{{'L' if coeff == 'CL' else 'm'}}} - 1$ (%)")
                if r == len(cases) - 1:
                    ax.set_xlabel(_TSTAR)
        _top_legend(fig, axes[0, 0], ncols=2)
        _title(
            fig,
            "Figs. 8.6-8.9",
            "JI amplification factor over time (Eq. 1.1 per instant), Table 8.2 steps",
        )
        savefig(fig, path)


#: sweep -> (axis name, scale to the plotted unit, unit, reference value in SI).
_SWEEP_LABEL = {
    "altitude": ("altitude", 1 / 304.8, "kft", 21336.0),
    "mach": ("Mach number", 1.0, "-", 3.0),
    "alpha0": ("initial alpha", 1.0, "deg", 0.0),
    "jet0": ("initial jet p0", 1e-6, "MPa", 0.0),
}
_SWEEP_FIG = {
    ("alpha", "altitude"): 9,
    ("alpha", "mach"): 10,
    ("alpha", "alpha0"): 11,
    ("alpha", "jet0"): 12,
    ("jet", "altitude"): 13,
    ("jet", "mach"): 14,
    ("jet", "alpha0"): 15,
    ("jet", "jet0"): 16,
}


def draw_sweeps(sweeps: pd.DataFrame, path: Path):
    """Table 5.6 sweeps of the alpha and jet step responses (Figs. 5.9-5.16)."""
    plt = use_agg()
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    cmap = plt.get_cmap("viridis")  # sequential, no near-white middle
    with plt.rc_context(_RC):
        fig, axes = plt.subplots(4, 4, figsize=(10.0, 8.5), layout="constrained")
        for si, step in enumerate(("alpha", "jet")):
            what = "8.8 deg alpha step" if step == "alpha" else "1.47 MPa jet step"
            swept = set(sweeps.loc[sweeps["step"] == step, "sweep"])
            last = max((i for i, q in enumerate(_SWEEP_LABEL) if q in swept), default=-1)
            for pi, param in enumerate(_SWEEP_LABEL):
                sub = sweeps[(sweeps["step"] == step) & (sweeps["sweep"] == param)]
                vals = sorted(sub["sweep_value"].unique())
                name, scale, unit, ref = _SWEEP_LABEL[param]
                num = f"Fig. 5.{_SWEEP_FIG[step, param]}"
                if not vals:
                    for c in range(2):
                        _no_data(axes[pi, 2 * si + c], f"{num}: no {name} sweep in this run")
                    continue
                ref_v = min(vals, key=lambda v: abs(v - ref))
                norm = Normalize(min(vals) * scale, max(vals) * scale)
                for c, col in enumerate(_COEFF):
                    ax = axes[pi, 2 * si + c]
                    curves = []
                    for v in vals:
                        d = sub[sub["sweep_value"] == v]
                        y = _resp(d, col)
                        curves.append(y)
                        ax.plot(d["t_star"], y, color=cmap(norm(v * scale)), lw=0.9)
                    d = sub[sub["sweep_value"] == ref_v]
                    ax.plot(d["t_star"], _resp(d, col), "k--", lw=0.9)
                    # curves hidden under one another: say so in words
                    spread = np.ptp(np.array(curves), axis=0).max()
                    pct = spread / max(np.abs(np.array(curves)).max(), 1e-300) * 100.0
                    if len(vals) > 1 and pct < 5.0:
                        ax.text(
                            0.5,
                            0.5,
                            f"all {len(vals)} curves within {pct:.1f} %\nof the peak (overlaid)",
                            ha="center",
                            va="center",
                            transform=ax.transAxes,
                            bbox={"fc": "white", "ec": "0.7"},
                        )
                    ax.set_title(f"{num}, {what}: {'lift' if c == 0 else 'moment'}")
                    ax.set_ylabel(r"$\Delta$" + _COEFF[col] + " (-)")
                    if pi == last:  # the lowest panel with data carries the x label
                        ax.set_xlabel(_TSTAR)
                    if c == 1:
                        fig.colorbar(
                            ScalarMappable(norm=norm, cmap=cmap), ax=ax, label=f"{name} ({unit})"
                        )
        _title(
            fig,
            "Figs. 5.9-5.16",
            "Table 5.6 sweeps, finned vehicle; colour = swept value (purple low, yellow high),\n"
            "dashed black = reference (70 kft, Mach 3, alpha 0, jet off)",
        )
        savefig(fig, path)


def _is_memory(df: pd.DataFrame) -> pd.Series:
    return df["memory"].astype(str).str.lower().eq("true")


#: Legend of the unsteady curves of Figs. 5.17-5.19 (the moving body: its rates, the
#: apparent mass, the crossflow lag and the fins' indicial memory).
_UNSTEADY = "unsteady (rates, apparent mass, lags)"


def draw_frequency(freq: pd.DataFrame, path: Path):
    """Pitch and bending histories at k = 0.01, 0.1, 1 (Figs. 5.17-5.19)."""
    plt = use_agg()
    ks = sorted(freq["k"].unique())
    inputs = [("pitch", "pitch 5 deg"), ("structure", "bending 0.5 % L")]
    with plt.rc_context(_RC):
        fig, axes = plt.subplots(
            max(len(ks), 1),
            4,
            figsize=(10.0, 2.0 * max(len(ks), 1) + 1.0),
            layout="constrained",
            squeeze=False,
        )
        if not ks:
            for ax in axes.ravel():
                _no_data(ax, "no frequency sweep in frequency.csv")
        gaps = []  # max |memory - quasi-steady| / max |quasi-steady| per panel
        for r, k in enumerate(ks):
            num = {0.01: "Fig. 5.17", 0.1: "Fig. 5.18", 1.0: "Fig. 5.19"}.get(k, "k")
            for i, (what, label) in enumerate(inputs):
                for c, col in enumerate(_COEFF):
                    ax = axes[r, 2 * i + c]
                    sel = (freq["k"] == k) & (freq["input"] == what)
                    qs = freq[sel & ~_is_memory(freq)]
                    mem = freq[sel & _is_memory(freq)]
                    if qs.empty or mem.empty:
                        _no_data(ax, f"no {what} histories at k = {k:g}")
                        continue
                    scale = np.abs(qs[col]).max() or 1.0
                    ax.plot(qs["cycles"], qs[col] / scale, "k-", lw=0.9, label="quasi-steady")
                    ax.plot(mem["cycles"], mem[col] / scale, "C3--", lw=0.9, label=_UNSTEADY)
                    gaps.append(np.abs(mem[col].to_numpy() - qs[col].to_numpy()).max() / scale)
                    ax.set_title(f"{num}, k = {k:g}, {label}: {'lift' if c == 0 else 'moment'}")
                    sym = _COEFF[col].strip("$")
                    ax.set_ylabel(rf"${sym}\,/\,\max|{sym}^{{qs}}|$ (-)")
                    if r == len(ks) - 1:
                        ax.set_xlabel("cycles t / T (-)")
        same = [g < 1e-3 for g in gaps]
        if any(same) and len(axes[0, 0].lines) > 1:  # say so, rather than show one line for two
            where = "every panel" if all(same) else f"{sum(same)} of {len(same)} panels"
            axes[0, 0].lines[1].set_label(
                f"{_UNSTEADY} (coincides with quasi-steady in {where}: "
                f"difference < 0.1 % of the peak)"
            )
        _top_legend(fig, axes[0, 0], ncols=2)
        _title(
            fig,
            "Figs. 5.17-5.19",
            "sinusoidal pitch and bending at reduced frequency k (Eq. 5.1), finless, "
            "Mach 3, 70 kft",
        )
        savefig(fig, path)


def draw_jet_pulse_overlay(overlay: pd.DataFrame, path: Path):
    """Jet-on and inverted jet-off pulse responses overlaid, per k (Figs. 5.20-5.21)."""
    plt = use_agg()
    ks = sorted(overlay["k"].unique()) if len(overlay) else []
    styles = {
        ("memory", "on"): ("C3", "-", "with memory: jet on"),
        ("memory", "off-inverted"): ("C0", "--", "with memory: jet off x (-1)"),
        ("quasi-steady", "on"): ("k", ":", "quasi-steady: jet on and jet off x (-1)"),
        ("quasi-steady", "off-inverted"): ("k", ":", None),  # same curve, one legend entry
    }
    with plt.rc_context(_RC):
        fig, axes = plt.subplots(
            max(len(ks), 1),
            2,
            figsize=(7.5, 2.0 * max(len(ks), 1) + 1.0),
            layout="constrained",
            squeeze=False,
        )
        if not ks:
            for ax in axes.ravel():
                _no_data(ax, "no complete jet half period in fig_5_20_21_jet_pulse_overlay.csv")
        for r, k in enumerate(ks):
            num = "Fig. 5.21" if k >= 1.0 else "Fig. 5.20"
            sub = overlay[overlay["k"] == k]
            for c, coeff in enumerate(("CL", "Cm")):
                ax = axes[r, c]
                for (model, switch), (color, ls, label) in styles.items():
                    part = sub[(sub["model"] == model) & (sub["switch"] == switch)]
                    for j, (_, d) in enumerate(part.groupby("cycle")):
                        ax.plot(
                            d["tau"],
                            d[coeff],
                            color=color,
                            ls=ls,
                            lw=1.2 if model == "memory" else 0.9,
                            label=label if j == 0 else None,
                        )
                ax.set_title(f"{num}, k = {k:g}: {'lift' if c == 0 else 'pitch moment'}")
                sym = "C_L" if coeff == "CL" else "C_m"
                ax.set_ylabel(rf"$\Delta {sym}\,/\,\max|\Delta {sym}^{{qs}}|$ (-)")
                # the responses settle early in the half period: show where they change
                settle = 0.0
                for _, d in sub.groupby(["model", "switch", "cycle"]):
                    y = d[coeff].to_numpy()
                    moving = np.abs(y - y[-1]) > 0.02 * max(np.abs(y).max(), 1e-300)
                    if moving.any():
                        settle = max(settle, float(d["tau"].to_numpy()[moving][-1]))
                ax.set_xlim(0.0, min(0.5, max(1.5 * settle, 0.05)))
                if r == len(ks) - 1:
                    ax.set_xlabel("time since the jet switch t / T (-)")
        _top_legend(fig, axes[0, 0], ncols=3)
        _title(
            fig,
            "Figs. 5.20-5.21",
            "attitude-jet pulses (1 MPa, half period on), finless, Mach 3, 70 kft;\n"
            "jet-off response x (-1) overlaid on the jet-on response, one curve per cycle",
        )
        savefig(fig, path)


def draw(out_dir) -> list[Path]:
    """Draw every figure of the study from the CSV files in ``out_dir`` (the protocol)."""
    out_dir = Path(out_dir)
    steps = pd.read_csv(out_dir / "step_responses.csv")
    paths = {key: out_dir / name for key, name in FIGURES.items()}
    draw_ch5_steps(steps, paths["ch5_steps"])
    draw_ch8_steps(steps, paths["ch8_steps"])
    draw_ch8_amplification(pd.read_csv(out_dir / "amplification.csv"), paths["ch8_amplification"])
    draw_sweeps(pd.read_csv(out_dir / "sweeps.csv"), paths["sweeps"])
    draw_frequency(pd.read_csv(out_dir / "frequency.csv"), paths["frequency"])
    draw_jet_pulse_overlay(
        pd.read_csv(out_dir / "fig_5_20_21_jet_pulse_overlay.csv"), paths["jet_pulse_overlay"]
    )
    return list(paths.values())


draw_all = draw
