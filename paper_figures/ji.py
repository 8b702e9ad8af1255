"""Figures of the jet-interaction study, drawn from the CSV tables of ``fsji_cases.studies.ji``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from paper_figures._style import savefig, use_agg


def flat_plate_figures(out_dir: str | Path) -> list[Path]:
    """Figs. 4.1-4.2 analogs (stream-wise and span-wise p/p_inf) and the plate field map."""
    out_dir = Path(out_dir)
    plt = use_agg()
    dist = pd.read_csv(out_dir / "flat_plate_distributions.csv")
    summ = pd.read_csv(out_dir / "table_4_1_flat_plate_summary.csv")
    paths = []
    for test, fig_no in ((1, "4_1"), (2, "4_2")):
        d = dist[dist.test == test]
        s = summ[summ.test == test].iloc[0]
        fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
        sw = d[d.direction == "streamwise"]
        a.plot(sw.x_over_b, sw.p_ratio, "k-", label="model (y = 0)")
        a.axvline(-s.x_s_over_b, color="tab:red", ls="--", lw=0.8, label="separation x_s")
        a.axhline(s.plateau1_ratio, color="tab:blue", ls=":", lw=0.8, label="p_p1 (Eq. 2.20)")
        a.axhline(s.plateau2_ratio, color="tab:green", ls=":", lw=0.8, label="p_p2 (Eq. 2.21)")
        a.set_xlabel("x / b_e (stream-wise, jet at 0)")
        a.set_ylabel("p / p_inf")
        a.set_title(f"Test {test}: M {s.mach:.2f}, PR {s.PR:.1f} -- stream-wise")
        a.legend(fontsize=7)
        for st, sub in d[d.direction == "spanwise"].groupby("station_over_b"):
            b.plot(sub.y_over_b, sub.p_ratio, label=f"x/b_e = {st:g}")
        b.set_xlabel("y / b_e (span-wise)")
        b.set_ylabel("p / p_inf")
        b.set_title("span-wise")
        b.legend(fontsize=7)
        paths.append(savefig(fig, out_dir / f"fig_{fig_no}_flat_plate_test{test}.png"))
    field = pd.read_csv(out_dir / "flat_plate_field.csv")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (test, f) in zip(axes, field.groupby("test"), strict=True):
        xs = np.unique(f.x_over_b)
        ys = np.unique(f.y_over_b)
        z = f.sort_values(["x_over_b", "y_over_b"]).p_ratio.to_numpy().reshape(xs.size, ys.size)
        cs = ax.contourf(xs, ys, z.T, levels=21, cmap="coolwarm")
        fig.colorbar(cs, ax=ax, label="p / p_inf")
        ax.set_title(f"Test {test}: model p/p_inf on the plate")
        ax.set_xlabel("x / b_e")
        ax.set_ylabel("y / b_e")
        ax.set_aspect("equal")
    paths.append(savefig(fig, out_dir / "fig_2_3_flat_plate_field.png"))
    return paths


def _svm_line(svm_row, fixed: dict, xname: str, yname: str, xs):
    """y(x) on the SVM plane with the third feature fixed (None if vertical / absent)."""
    if svm_row is None or svm_row.get("status") != "fitted":
        return None
    cy = svm_row[f"coef_{yname}"]
    if abs(cy) < 1e-12:
        return None
    rest = svm_row["intercept"] + sum(svm_row[f"coef_{k}"] * v for k, v in fixed.items())
    return -(svm_row[f"coef_{xname}"] * xs + rest) / cy


def amplification_figures(out_dir: str | Path) -> list[Path]:
    """Figs. 5.1 / 8.1-8.2 analogs: K_F over alpha, tip deflection and jet pressure, SVM line."""
    out_dir = Path(out_dir)
    plt = use_agg()
    paths = []
    labels = {"k_normal": "K normal force", "k_moment": "K pitch moment"}
    for name in ("baseline", "finned"):
        amp = pd.read_csv(out_dir / f"amplification_{name}.csv")
        svm = pd.read_csv(out_dir / f"svm_{name}.csv")
        p_mid = 1.0 if np.isclose(amp.p0_MPa, 1.0).any() else float(np.median(amp.p0_MPa.unique()))
        fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
        for row, col in enumerate(("k_normal", "k_moment")):
            srow = svm[svm.quantity == col]
            srow = None if srow.empty else srow.iloc[0].to_dict()
            a0 = axes[row, 0]
            for p0, sub in amp[amp.tip_pct == 0].groupby("p0_MPa"):
                a0.plot(sub.alpha_deg, sub[col], marker=".", label=f"p0 = {p0:g} MPa")
            a0.axhline(1.0, color="k", lw=0.8)
            a0.set_xlabel("alpha (deg; > 0: jet windward)")
            a0.set_ylabel(labels[col])
            a0.set_title(f"{name}: undeformed")
            a0.legend(fontsize=7)
            for ax, (xn, yn, fix, sel) in zip(
                axes[row, 1:],
                (
                    ("alpha_deg", "tip_pct", {"p0_MPa": p_mid}, np.isclose(amp.p0_MPa, p_mid)),
                    ("alpha_deg", "p0_MPa", {"tip_pct": 0.0}, amp.tip_pct == 0),
                ),
                strict=True,
            ):
                sub = amp[sel]
                gain = sub[col] > 1
                ax.scatter(sub[xn][gain], sub[yn][gain], c="tab:blue", s=14, label="K > 1 (gain)")
                ax.scatter(sub[xn][~gain], sub[yn][~gain], c="tab:red", s=14, label="K < 1 (loss)")
                xs = np.linspace(sub[xn].min(), sub[xn].max(), 50)
                ys = _svm_line(srow, fix, xn, yn, xs)
                if ys is not None:
                    ok = (ys >= sub[yn].min()) & (ys <= sub[yn].max())
                    ax.plot(xs[ok], ys[ok], "k-", label="linear SVM")
                status = "SVM: " + (srow["status"] if srow else "n/a")
                ax.set_title(
                    f"{labels[col]} ({', '.join(f'{k}={v:g}' for k, v in fix.items())})\n{status}",
                    fontsize=8,
                )
                ax.set_xlabel(xn)
                ax.set_ylabel(yn)
                ax.legend(fontsize=7)
        fig.suptitle(f"{name} vehicle, Mach 3, 70 kft: semi-empirical JI (not RANS CFD)")
        paths.append(savefig(fig, out_dir / f"fig_5_1_amplification_{name}.png"))
    return paths


def flight_figures(out_dir: str | Path) -> list[Path]:
    """Figs. 4.10-4.15 analogs: amplification factors, alpha, deformation, accelerations, q."""
    out_dir = Path(out_dir)
    plt = use_agg()
    paths = []
    styles = {"EEF": "k-", "EJF": "tab:red", "EER": "k--", "EJR": "tab:blue"}
    for kind, nums in (("impulse", ("4_10", "4_11", "4_12")), ("step", ("4_13", "4_14", "4_15"))):
        runs = {}
        for combo in styles:
            p = out_dir / "flight" / f"{kind}_{combo}.csv"
            if p.exists():
                runs[combo] = pd.read_csv(p)
        if not runs:
            continue
        specs = (
            (nums[0], (("jet_amp_normal", "K normal force"), ("jet_amp_moment", "K pitch moment"))),
            (
                nums[1],
                (("alpha_deg", "alpha (deg)"), ("tip_deflection", "nose-tip deflection (m)")),
            ),
            (nums[2], (("normal_accel_g", "normal acceleration (g)"), ("q", "pitch rate (rad/s)"))),
        )
        for num, panels in specs:
            fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), constrained_layout=True)
            for ax, (col, lab) in zip(axes, panels, strict=True):
                for combo, df in runs.items():
                    if col not in df:
                        continue
                    st = styles[combo]
                    kw = {"color": st} if not st.startswith("k") else {"color": "k", "ls": st[1:]}
                    ax.plot(df.t, df[col], lw=1.1, label=combo, **kw)
                ax.set_xlabel("t (s)")
                ax.set_ylabel(lab)
                ax.axvline(1.0, color="0.7", lw=0.6)
                ax.legend(fontsize=7)
            fig.suptitle(
                f"{kind} (Table 4.4), Mach 3, 15 km: E = shock-expansion + piston theory; "
                "E/J = ideal jet / semi-empirical JI; F/R = elastic / rigid",
                fontsize=8,
            )
            paths.append(savefig(fig, out_dir / f"fig_{num}_{kind}.png"))
    return paths


def draw(out_dir) -> list[Path]:
    """Draw every figure of the study into ``out_dir`` (the :mod:`paper_figures` protocol)."""
    return flat_plate_figures(out_dir) + amplification_figures(out_dir) + flight_figures(out_dir)
