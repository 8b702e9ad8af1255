"""Figures of the Sec. 7.2 study (Figs. 7.3-7.12), drawn from the saved CSV tables.

Reads ``static_deflection.csv``, ``static_sigma.csv``, ``flight_peaks.csv``,
``responses/<case>.csv`` and ``flight_gap_sensitivity.csv`` written by
:mod:`fsji_cases.studies.flight`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from paper_figures._style import savefig, use_agg

__all__ = ["draw", "draw_all", "draw_gap", "draw_responses", "draw_static"]

_STATIC_PANELS = (
    ("CL", "lift coefficient $C_L$ (-)"),
    ("CD", "drag coefficient $C_D$ (-)"),
    ("Cm", "pitching moment $C_m$ about c.g. (-)"),
    ("static_margin", "static margin, Eq. 7.2 (fraction of $L$)"),
)
#: legend text of the grouping columns of the static tables
_GROUP_LABELS = {
    "deflection_pct": lambda v: f"tip deflection {v:g} % of $L$",
    "sigma": lambda v: rf"$\sigma$ = {v:g}",
}


def _group_label(group: str, value) -> str:
    return _GROUP_LABELS.get(group, lambda v: f"{group} = {v:g}")(value)


def draw_static(table: pd.DataFrame, group: str, path: Path, title: str, *, fixed_pct=None):
    """Plot C_L, C_D, C_m, static margin vs alpha, one line per value of ``group``.

    Parameters
    ----------
    table : DataFrame
        ``static_deflection.csv`` or ``static_sigma.csv``.
    group : str
        Column distinguishing the lines (``deflection_pct`` or ``sigma``).
    path : Path
        Output PNG.
    title : str
    fixed_pct : float, optional
        For ``sigma`` tables: the deflection level of the C_L, C_D, C_m panels; the
        static-margin panel shows every level.
    """
    plt = use_agg()
    fig, axes = plt.subplots(2, 2, figsize=(9, 7), sharex=True, layout="constrained")
    values = sorted(table[group].unique())
    cmap = plt.get_cmap("viridis")
    styles = {1.0: ":", 3.0: "-", 5.0: "--"}
    for ax, (col, label) in zip(axes.ravel(), _STATIC_PANELS):
        for i, v in enumerate(values):
            sub = table[table[group] == v]
            color = cmap(i / max(len(values) - 1, 1))
            if fixed_pct is None:
                ax.plot(sub["alpha_deg"], sub[col], color=color, label=_group_label(group, v))
            elif col != "static_margin":
                s = sub[sub["deflection_pct"] == fixed_pct]
                ax.plot(s["alpha_deg"], s[col], color=color, label=_group_label(group, v))
            else:
                for pct, s in sub.groupby("deflection_pct"):
                    ax.plot(
                        s["alpha_deg"],
                        s[col],
                        color=color,
                        ls=styles.get(pct, "-"),
                        label=f"{_group_label(group, v)}, {pct:g} % of $L$",
                    )
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if col == "static_margin":
            # x_cp = x_cg - M/N blows up where the deformed body's N passes through 0
            ax.set_ylim(-0.3, 0.3)
            ax.set_title("clipped to $\\pm$0.3: $x_{cp}$ diverges where $C_N$ passes 0", fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("angle of attack (deg)")
    axes[0, 0].legend(fontsize=8)
    axes[1, 1].legend(fontsize=6, ncol=2)
    fig.suptitle(title)
    return savefig(fig, path)


_PERF = (
    ("normal_accel_g", "normal acceleration (g)"),
    ("gamma_dot_deg", r"$\dot\gamma$ (deg/s)"),
    ("gamma_ddot_deg", r"$\ddot\gamma$ (deg/s$^2$)"),
    ("V", "velocity (m/s)"),
)
_STRUCT = (
    ("alpha_deg", "angle of attack (deg)"),
    ("q_deg", "pitch rate (deg/s)"),
    ("tip_deflection_mm", "nose-tip deflection (mm)"),
    ("eta_1", r"first bending mode $\eta_1$ (kg$^{1/2}$ m)"),  # mass-normalized mode
)


def _history_label(label: str) -> str:
    """``"25 Hz, sigma 0"`` (the study's case label) as ``"f1 = 25 Hz, sigma = 0"``."""
    if label == "rigid":
        return label
    freq, _, sigma = label.partition(", sigma ")
    return rf"$f_1$ = {freq}, $\sigma$ = {sigma}" if sigma else label


def draw_responses(histories: dict[str, pd.DataFrame], path: Path, title: str, panels):
    """Plot time histories (one line per label) in a 2 x 2 grid of ``panels``."""
    plt = use_agg()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True, layout="constrained")
    cmap = plt.get_cmap("plasma")
    n = len(histories)
    for i, (label, df) in enumerate(histories.items()):
        d = df.copy()
        d["gamma_dot_deg"] = np.degrees(d["gamma_dot"])
        d["gamma_ddot_deg"] = np.degrees(d["gamma_ddot"])
        d["q_deg"] = np.degrees(d["q"])
        d["tip_deflection_mm"] = 1e3 * d["tip_deflection"]
        color = "k" if "rigid" in label else cmap(i / max(n, 1))
        for ax, (col, ylabel) in zip(axes.ravel(), panels):
            if col in d:
                ax.plot(d["t"], d[col], color=color, lw=1.1, label=_history_label(label))
            ax.set_ylabel(ylabel)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    return savefig(fig, path)


def draw_all(out_dir: str | Path) -> list[Path]:
    """Draw Figs. 7.3-7.12 (and the stiffness-gap figure) into ``out_dir`` from the CSV files."""
    out_dir = Path(out_dir)
    written = []
    if (out_dir / "flight_gap_sensitivity.csv").exists():
        gap = pd.read_csv(out_dir / "flight_gap_sensitivity.csv")
        written.append(draw_gap(gap, out_dir / "fig_flight_gap_sensitivity.png"))
    sd = pd.read_csv(out_dir / "static_deflection.csv")
    written.append(
        draw_static(
            sd,
            "deflection_pct",
            out_dir / "fig_7_3_static_deflection.png",
            "Fig. 7.3: Mach 3, 40 kft, Configuration 1, tip deflection % of L",
        )
    )
    ss = pd.read_csv(out_dir / "static_sigma.csv")
    written.append(
        draw_static(
            ss,
            "sigma",
            out_dir / "fig_7_4_static_sigma.png",
            r"Fig. 7.4: Configuration 1 ($\sigma$ = 0) to 2 ($\sigma$ = 1); "
            r"$C_L$, $C_D$, $C_m$ at a tip deflection of 3 % of $L$",
            fixed_pct=3.0,
        )
    )
    peaks = pd.read_csv(out_dir / "flight_peaks.csv")
    resp = out_dir / "responses"

    def load(sel):
        out = {}
        for _, r in sel.iterrows():
            lab = "rigid" if not r["elastic"] else f"{r['f1_hz']:g} Hz, sigma {r['sigma']:g}"
            out[lab] = pd.read_csv(resp / f"{r['id']}.csv")
        return out

    figno = {
        ("stiffness", "short"): (5, 6),
        ("stiffness", "long"): (7, 8),
        ("config", "short"): (9, 10),
        ("config", "long"): (11, 12),
    }
    for (study, dur), (fp, fs) in figno.items():
        d = peaks[peaks["duration"] == dur]
        if study == "stiffness":
            sel = d[(d["sigma"] == 0.0) & d["elastic"]]
            what = (
                f"first bending {sel['f1_hz'].min():g}-{sel['f1_hz'].max():g} Hz, Configuration 1"
            )
            sel = pd.concat([sel, d[~d["elastic"].astype(bool)]])
        else:
            sel = d[(d["f1_hz"] == 25.0) & d["elastic"]]
            what = "Configuration 1 to 2 at 25 Hz"
        hist = load(sel)
        written.append(
            draw_responses(
                hist,
                out_dir / f"fig_7_{fp}_{study}_{dur}_performance.png",
                f"Fig. 7.{fp}: performance, {dur} impulse, {what}",
                _PERF,
            )
        )
        written.append(
            draw_responses(
                hist,
                out_dir / f"fig_7_{fs}_{study}_{dur}_structure.png",
                f"Fig. 7.{fs}: flight and structural response, {dur} impulse, {what}",
                _STRUCT,
            )
        )
    return written


_GAP_LABELS = {
    "damping_ratio": "modal damping ratio (-)",
    "n_modes": "bending modes kept (-)",
    "impulse_scale": "Eq. 7.3 force amplitude / stated (-)",
    "stiffness_scale": "both bending frequencies / stated 25, 40 Hz (-)",
}
#: Metrics drawn (the CSV also holds gamma_ddot, a central difference whose peak swings
#: by tens of percent at the softest setting and would flatten the other lines).
_GAP_METRICS = (
    ("normal_accel", "peak $a_n$"),
    ("gamma_dot", r"peak $\dot\gamma$"),
)


def draw_gap(table: pd.DataFrame, path: Path):
    """Tables 7.2 / 7.3 percentages against each unstated parameter, beside the dissertation's.

    One column of panels per parameter, Table 7.2 (40 -> 25 Hz) on top and Table 7.3
    (Configuration 1 -> 2) below; a line per metric (peak a_n and gamma_dot) and impulse
    (solid short, dashed long), the dissertation's value of the same colour and style as a thin
    horizontal line at the right edge; grey vertical line: our default.
    """
    plt = use_agg()
    params = list(dict.fromkeys(table["parameter"]))
    fig, axes = plt.subplots(
        2, len(params), figsize=(3.6 * len(params), 6.6), squeeze=False, layout="constrained"
    )
    styles = {"short": "-", "long": "--"}
    for j, name in enumerate(params):
        for i, tab in enumerate(("Table 7.2", "Table 7.3")):
            ax = axes[i, j]
            d = table[(table["parameter"] == name) & (table["table"] == tab)]
            for k, (metric, label) in enumerate(_GAP_METRICS):
                col = f"C{k}"
                for dur, g in d[d["metric"] == metric].groupby("impulse", sort=False):
                    g = g.sort_values("value")
                    ls = styles.get(dur, "-")
                    ax.plot(g["value"], g["ours_pct"], ls, marker="o", ms=3, color=col,
                            label=f"{label}, {dur} (ours)")  # fmt: skip
                    ax.axhline(g["dissertation_pct"].iloc[0], color=col, ls=ls, lw=1.6,
                               xmin=0.9)  # fmt: skip
            default = d.loc[d["is_default"], "value"]
            if len(default):
                ax.axvline(float(default.iloc[0]), color="0.6", lw=0.8)
            ax.set_xlabel(_GAP_LABELS.get(name, name))
            what = "40 -> 25 Hz" if tab == "Table 7.2" else "Config. 1 -> 2 at 25 Hz"
            ax.set_ylabel(f"{tab} increase, {what} (%)")
            ax.grid(alpha=0.3)
    from matplotlib.lines import Line2D

    handles, labels = axes[0, 0].get_legend_handles_labels()
    handles.append(Line2D([], [], color="0.4", lw=1.6, label="dissertation (tick at the right)"))
    handles.append(Line2D([], [], color="0.6", lw=0.8, label="our default"))
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 4), fontsize=8)
    fig.suptitle(
        "Flexible-vehicle effect (Tables 7.2 / 7.3) against parameters the dissertation does "
        "not state, Mach 3, 40 kft, one parameter changed at a time",
        fontsize=9,
    )
    return savefig(fig, path)


def draw(out_dir) -> list[Path]:
    """Draw every figure of the study into ``out_dir`` (the :mod:`paper_figures` protocol)."""
    return draw_all(out_dir)
