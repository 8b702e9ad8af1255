"""Sec. 6.1 / 6.2.1 of the ROM study: the steady model and Table 6.4.

Latin hypercube of the Table 6.1 parameters mapped to the Table 6.2 inputs (Fig. 6.1
clustering); the truth's Cp field and loads at each sample; POD + Kriging field
candidates and direct load Krigings, all scored by closed-form leave-one-out; the
selected model refitted on all data (:func:`final_model`).
"""

from __future__ import annotations

import io
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

import romkit
from fsji_cases.envelope import FSJI_INPUTS, fsji_clustered_sample
from fsji_cases.loads_rom import PerOutputKriging, SteadyLoadsROM, VaryingOutputs
from fsji_cases.studies.rom.config import SOURCE_NOTE, Settings, kriging, piece_store
from fsji_cases.studies.rom.truth import SteadyTruth, steady_task, steady_truth
from romkit import PODBasis, PODSurrogate
from romkit.utils import atomic_to_csv
from romkit.validation import bootstrap_median_ci, leave_one_out

__all__ = [
    "LOG_OFFSET",
    "MODE_GROUPS",
    "TABLE_6_4_DISSERTATION",
    "TABLE_6_5",
    "design",
    "field_candidates",
    "final_model",
    "from_log_pq",
    "load_candidates",
    "load_errors",
    "pq_offset",
    "run_steady",
    "steady_piece",
    "table_6_4",
    "to_log_pq",
    "truncate_separate",
]

#: Table 6.4 dissertation values: quantity -> (median, lower, upper)
TABLE_6_4_DISSERTATION = {
    "p/q": (0.051, 0.049, 0.054),
    "C_X": (0.044, 0.039, 0.050),
    "C_Y": (0.027, 0.022, 0.034),
    "C_Z": (0.065, 0.057, 0.074),
    "C_MX": (0.506, 0.408, 0.606),
    "C_MY": (0.107, 0.088, 0.128),
    "C_MZ": (0.055, 0.047, 0.065),
}

#: Table 6.5, the cross-validation point of Fig. 6.2, in Table 6.2 units
#: (jet throttles given in % of the maximum, 10 MPa)
TABLE_6_5 = np.array([19.5, 3.87, -8.88, -21.8, -1.12, 0.593, 2.19, -2.40, 3.20])


def design(n: int, seed: int):
    """Latin hypercube of Table 6.1 mapped to the Table 6.2 inputs (Fig. 6.1 clustering)."""
    return fsji_clustered_sample(n, optimization="maximin", random_state=seed + n)


def _regressor(strategy: str, s: Settings):
    """Direct load model: one Kriging for all loads (shared theta) or one per load."""
    if strategy == "shared":
        return kriging(s)
    if strategy == "per_output":
        return PerOutputKriging(kriging(s))
    raise ValueError(f"`strategy` must be 'shared' or 'per_output'; got {strategy!r}.")


#: field strategies -> ``PODSurrogate(mode_groups=...)``: one Kriging (theta) for all
#: modes, modes grouped by amplitude variance (romkit's default), one Kriging per mode
MODE_GROUPS = {"shared": 1, "grouped": "auto", "separate": "separate"}


def _field_model(strategy: str, r: int, s: Settings, functionals=None):
    if strategy not in MODE_GROUPS:
        raise ValueError(f"`strategy` must be one of {tuple(MODE_GROUPS)}; got {strategy!r}.")
    return PODSurrogate(
        basis=PODBasis(n_components=r),
        regressor=kriging(s),
        functionals=functionals,
        mode_groups=MODE_GROUPS[strategy],
    )


def _pq_mae(cp_true, cp_pred):
    """Mean absolute error of p/q over the panels, one value per sample (Table 6.4)."""
    return np.mean(np.abs(cp_pred - cp_true), axis=1)


#: offset of the log transform of p/q (keeps the vacuum-capped leeward panels finite)
LOG_OFFSET = 0.01


def pq_offset(X) -> np.ndarray:
    """``p_inf / q = 2 / (gamma M^2)`` per Table 6.2 input row (Mach in column 1)."""
    return 2.0 / (1.4 * np.asarray(X, dtype=float)[:, 1] ** 2)


def to_log_pq(X, cp) -> np.ndarray:
    """Apply the ``log_pq`` field transform: ``g = log(p/q + c)``, ``p/q = Cp + p_inf/q``."""
    return np.log(np.maximum(cp + pq_offset(X)[:, None] + LOG_OFFSET, 1e-300))


def from_log_pq(X, g) -> np.ndarray:
    """Inverse of :func:`to_log_pq`: ``Cp = exp(g) - c - p_inf/q``."""
    return np.exp(g) - LOG_OFFSET - pq_offset(X)[:, None]


def register_model_types():
    """Let :func:`romkit.save` / :func:`romkit.load` store the steady ROM (no pickle).

    Declares the attributes of the case package's regressors and of
    :class:`~fsji_cases.loads_rom.SteadyLoadsROM`; its field transform is stored
    as a label of the fixed table ``{"cp": None, "log_pq": (to_log_pq, from_log_pq)}``.
    Idempotent. Returns ``SteadyLoadsROM`` (the class a model file must hold).
    """
    romkit.register_model_type(
        PerOutputKriging,
        {
            "estimator": romkit.Kriging | None,
            "groups_": list[np.ndarray],
            "estimators_": list[romkit.Kriging],
            "_single": bool,
            "_takes": "plain",
            "n_outputs_": int,
            "n_features_in_": int,
            "feature_names_in_": np.ndarray,
        },
    )
    romkit.register_model_type(
        VaryingOutputs,
        {
            "regressor": object | None,
            "rtol": float,
            "constant_": np.ndarray,
            "varying_": np.ndarray,
            "regressor_": object | None,
            "n_features_in_": int,
            "feature_names_in_": np.ndarray,
        },
    )
    romkit.register_model_type(
        SteadyLoadsROM,
        {
            "field_model": romkit.PODSurrogate,
            "load_models": dict[str, object] | None,
            "choice": list[str] | tuple[str, ...] | None,
            "field_transform": {"cp": None, "log_pq": (to_log_pq, from_log_pq)},
            "field_model_": romkit.PODSurrogate,
            "load_models_": dict[str, tuple[list[int], object]],
            "choice_": tuple[str, ...],
            "n_loads_": int,
            "mode_loads_": np.ndarray,
            "mean_loads_": np.ndarray,
        },
    )
    return SteadyLoadsROM


def _transform(name, X, cp):
    return cp if name == "cp" else to_log_pq(X, cp)


def _inverse(name, X, g):
    return g if name == "cp" else from_log_pq(X, g)


def field_candidates(X, cp, s: Settings) -> tuple[pd.DataFrame, dict, dict]:
    """Closed-form LOO of the POD + Kriging field model for every candidate.

    Candidates: the modelled field (``cp`` itself, or ``log_pq``: the log of
    p/q, in which the jet-interaction pressure ratios, multiplicative on the
    jet-off pressure, become additive and their peaks are compressed), the POD
    mode count and the multi-output strategy. Returns a table (transform,
    strategy, modes, LOO median p/q MAE), the LOO Cp fields and the fitted
    surrogates, keyed ``(transform, strategy, modes)``.
    """
    n = X.shape[0]
    modes = tuple(r for r in s.modes if r < n)
    rows, fields, fitted = [], {}, {}
    for tr in s.transforms:
        Y = _transform(tr, X, cp)
        for strategy in s.field_strategies:
            counts = modes
            if strategy == "separate":
                # one Kriging per mode: a mode's fit and LOO amplitude do not depend on
                # the others, so one fit with the most modes gives every smaller count
                counts = tuple(r for r in modes if r <= s.separate_max_modes) or modes[:1]
                sur = _field_model(strategy, max(counts), s).fit(X, Y)
                for r in counts:
                    fitted[(tr, strategy, r)] = truncate_separate(sur, r)
            else:
                for r in counts:
                    fitted[(tr, strategy, r)] = _field_model(strategy, r, s).fit(X, Y)
            for r in counts:
                key = (tr, strategy, r)
                fields[key] = _inverse(tr, X, fitted[key].loo_predict())
                e = _pq_mae(cp, fields[key])
                rows.append(
                    {
                        "transform": tr,
                        "strategy": strategy,
                        "modes": r,
                        "median_pq_mae": float(np.median(e)),
                    }
                )
    return pd.DataFrame(rows), fields, fitted


def truncate_separate(sur, r: int):
    """Cut a fitted POD surrogate with one Kriging per mode to its first ``r`` modes.

    With ``mode_groups="separate"`` the regressor of mode ``j`` is fitted on
    amplitude ``j`` alone, and the first ``r`` POD modes of an SVD do not
    depend on how many are kept, so the cut model is the model fitted with
    ``r`` modes (tested against a refit), without refitting.
    """
    if sur.mode_groups != "separate":
        raise ValueError(f"`sur` must have mode_groups='separate'; got {sur.mode_groups!r}.")
    return sur.truncate(r)


def load_candidates(X, loads, s: Settings) -> dict:
    """Closed-form LOO of the direct Kriging of the loads, per strategy."""
    return {
        strategy: leave_one_out(_regressor(strategy, s), X, loads).predictions
        for strategy in s.load_strategies
    }


def load_errors(q_true, q_pred, names, scale) -> pd.DataFrame:
    """Relative (``|dC|/|C|``) and scaled (``|dC|/rms(C)``) errors per sample and load.

    A load whose truth is zero to round-off everywhere (C_MX of a body of
    revolution: every pressure force passes through the axis) has no relative
    error; its relative-error column is left out and only the scaled error is
    reported.
    """
    out = {}
    for j, name in enumerate(names):
        d = np.abs(q_pred[:, j] - q_true[:, j])
        ref = np.abs(q_true[:, j])
        if scale[j] > 0 and np.all(ref > 1e-9 * scale[j]):
            out[f"rel_{name}"] = d / ref
        out[f"scaled_{name}"] = d / (scale[j] if scale[j] > 0 else 1.0)
    return pd.DataFrame(out)


def steady_piece(task) -> dict:
    """Truth snapshots, model selection and LOO errors for one design size (picklable)."""
    n, s = task["n"], task["settings"]
    truth = steady_truth(s)
    cs = design(n, s.seed)
    cp, loads, failures = steady_task((s.n_x, s.n_phi, cs.inputs))
    ok = np.array([i not in failures for i in range(n)])
    X = cs.inputs[ok]
    fail = pd.DataFrame(
        [
            {"n": n, "sample": i, "message": m, **dict(zip(_names(), cs.inputs[i]))}
            for i, m in failures.items()
        ],
        columns=["n", "sample", "message", *_names()],
    )
    names = truth.load_names
    scale = np.sqrt(np.mean(loads**2, axis=0))
    # coefficients whose truth is round-off relative to the other coefficients
    scale[scale < 1e-12 * scale.max()] = 0.0

    fixed = task.get("fixed")
    if fixed is not None:  # the configuration selected at a smaller size (see run_steady)
        tr, st, r = fixed["key"]
        s = replace(
            s,
            transforms=(tr,),
            field_strategies=(st,),
            modes=(r,),
            separate_max_modes=max(r, s.separate_max_modes),
            load_strategies=fixed["load_strategies"],
        )
    table, fields, fitted = field_candidates(X, cp, s)
    best = table.loc[table.median_pq_mae.idxmin()]
    key = (best["transform"], best["strategy"], int(best["modes"]))
    cp_loo = fields[key]
    q_int = cp_loo @ truth.functionals.T
    direct = load_candidates(X, loads, s)

    # per load: integrated from the field, or the better of the direct strategies
    choice, q_best = [], np.empty_like(loads)
    scores = {"integrated": q_int, **{f"direct_{k}": v for k, v in direct.items()}}
    for j, name in enumerate(names):
        if scale[j] == 0.0:  # identically zero truth: nothing to choose, integrate
            med, pick = dict.fromkeys(scores, 0.0), "integrated"
        else:
            med = {
                k: float(np.median(np.abs(v[:, j] - loads[:, j]) / scale[j]))
                for k, v in scores.items()
            }
            pick = min(med, key=med.get)
        choice.append(
            {"n": n, "load": name, "choice": pick, **{f"scaled_{k}": m for k, m in med.items()}}
        )
        q_best[:, j] = scores[pick][:, j]

    model_bytes = b""
    if task.get("final"):
        model = final_model(X, cp, loads, key, [c["choice"] for c in choice], truth, s, fitted[key])
        register_model_types()
        buf = io.BytesIO()  # a romkit model file (closed schema, no pickle)
        romkit.save(model, buf)
        model_bytes = buf.getvalue()
    err = pd.DataFrame({"n": n, "sample": np.flatnonzero(ok), "pq_mae": _pq_mae(cp, cp_loo)})
    err = pd.concat([err, load_errors(loads, q_best, names, scale)], axis=1)
    err_int = load_errors(loads, q_int, names, scale).add_suffix("_integrated")
    err = pd.concat([err, err_int], axis=1)
    for k, (name, *_rest) in enumerate(_input_columns()):
        err[name] = X[:, k]
    table.insert(0, "n", n)
    table["selected"] = [(r.transform, r.strategy, int(r.modes)) == key for r in table.itertuples()]

    # Fig. 6.2: the LOO sample nearest to the Table 6.5 condition (inputs scaled to ranges)
    span = np.array([hi - lo for _, lo, hi, _ in _input_columns()])
    i = int(np.argmin(np.linalg.norm((X - TABLE_6_5) / span, axis=1)))
    fig62 = pd.DataFrame(
        {
            "n": n,
            "sample": int(np.flatnonzero(ok)[i]),
            "x": truth.x,
            "phi": truth.phi,
            "cp_truth": cp[i],
            "cp_model": cp_loo[i],
        }
    )
    return {
        "errors": err,
        "field_selection": table,
        "load_selection": pd.DataFrame(choice),
        "fig_6_2": fig62,
        "inputs": pd.DataFrame(X, columns=_names()).assign(n=n),
        "failures": fail,
        "model": model_bytes,
    }


def final_model(X, cp, loads, key, choice, truth: SteadyTruth, s: Settings, fitted=None):
    """Fit the steady ROM with the LOO-selected field model and per-load choice on all data.

    ``fitted``: the selected field surrogate already fitted on ``(X, cp)``
    (reused instead of refitting it).
    """
    tr, strategy, r = key
    field = _field_model(strategy, r, s, truth.functionals)
    models = {f"direct_{k}": _regressor(k, s) for k in s.load_strategies}
    transform = None if tr == "cp" else (to_log_pq, from_log_pq)
    rom_ = SteadyLoadsROM(field, models, choice, field_transform=transform)
    return rom_.fit(X, cp, loads, fitted_field=fitted)


def _input_columns():
    return FSJI_INPUTS


def _names():
    return [c[0] for c in _input_columns()]


_STEADY_PARTS = ("errors", "field_selection", "load_selection", "fig_6_2", "inputs", "failures")


def table_6_4(errors: pd.DataFrame, load_names) -> pd.DataFrame:
    """Median and 95 % bootstrap CI (100 x n resamples) per quantity and design size.

    One row per (n, quantity, metric); ``metric`` is ``relative`` (the
    dissertation's ``|dC|/|C|``; MAE for p/q), ``scaled`` (``|dC|/rms(C)``) or
    ``relative_integrated`` / ``scaled_integrated`` (loads integrated from the
    predicted field, whatever the selection). Dissertation values beside ours.
    """
    rows = []
    for n, sub in errors.groupby("n", sort=True):
        cols = {("p/q", "relative"): sub["pq_mae"]}
        for name in load_names:
            for metric, col in (
                ("relative", f"rel_{name}"),
                ("scaled", f"scaled_{name}"),
                ("relative_integrated", f"rel_{name}_integrated"),
                ("scaled_integrated", f"scaled_{name}_integrated"),
            ):
                if col in sub and sub[col].notna().all():
                    cols[(name, metric)] = sub[col]
        ci = bootstrap_median_ci({f"{q}|{m}": v for (q, m), v in cols.items()}, random_state=int(n))
        for r in ci.itertuples():
            q, m = r.metric.split("|")
            d = TABLE_6_4_DISSERTATION.get(q) if m == "relative" else None
            rows.append(
                {
                    "n": int(n),
                    "quantity": q,
                    "metric": m,
                    "median": r.median,
                    "lower": r.lower,
                    "upper": r.upper,
                    "dissertation_median": d[0] if d else np.nan,
                    "dissertation_lower": d[1] if d else np.nan,
                    "dissertation_upper": d[2] if d else np.nan,
                }
            )
    out = pd.DataFrame(rows)
    # the aim: errors below the dissertation's CFD-trained model
    out["holds"] = np.where(
        out.dissertation_median.notna(), out["median"] <= out.dissertation_median, np.nan
    )
    out["source"] = SOURCE_NOTE
    return out


def run_steady(out_dir: Path, s: Settings, executor=None) -> dict[str, pd.DataFrame]:
    """Sec. 6.1 / 6.2.1 for every design size of ``s``; returns the steady tables and model."""
    store = piece_store(out_dir, s, "steady")
    done: dict = {}
    small = [n for n in s.sizes if n <= s.select_max_n] or sorted(s.sizes)[:1]
    large = [n for n in s.sizes if n not in small]
    final_n = max(s.sizes)

    def piece(k, n, suffix):
        return f"steady_{k}_n{n}{suffix}.csv"

    def encode(result, task):
        if not task["final"]:
            return result
        # the fitted steady ROM, as the bytes of a romkit model file
        return result | {"model": {"model": np.frombuffer(result["model"], np.uint8)}}

    def run_sizes(sizes, suffix, fixed):
        tasks = [{"n": n, "settings": s, "final": n == final_n, "fixed": fixed} for n in sizes]
        names = [{k: piece(k, n, suffix) for k in _STEADY_PARTS} for n in sizes]
        for nm, task in zip(names, tasks, strict=True):
            if task["final"]:
                nm["model"] = "steady_model.npz"
        for task, res in zip(tasks, store.map(steady_piece, tasks, names, executor, encode=encode)):
            done[task["n"]] = res

    # model selection over every candidate up to select_max_n samples; the larger designs
    # fit and cross-validate only the configuration selected at the largest of those
    run_sizes(small, "", None)
    if large:
        m = max(small)
        sel = done[m]["field_selection"]
        best = sel[sel["selected"].astype(bool)].iloc[0]
        loads_used = {c[len("direct_") :] for c in done[m]["load_selection"]["choice"]}
        fixed = {
            "key": (best["transform"], best["strategy"], int(best["modes"])),
            "load_strategies": tuple(k for k in s.load_strategies if k in loads_used)
            or s.load_strategies[:1],
        }
        run_sizes(large, f"_sel{m}", fixed)
    order = sorted(done)
    cat = {k: pd.concat([done[n][k] for n in order], ignore_index=True) for k in _STEADY_PARTS}
    names = steady_truth(s).load_names
    tables = {
        "steady_loo_errors": cat["errors"],
        "steady_field_selection": cat["field_selection"],
        "steady_load_selection": cat["load_selection"],
        "table_6_4_steady_loo": table_6_4(cat["errors"], names),
        "design_inputs": cat["inputs"][cat["inputs"].n == order[-1]],
        "pressure_map": cat["fig_6_2"][cat["fig_6_2"].n == order[-1]],
        "truth_failures": cat["failures"],
    }
    for name, df in tables.items():
        atomic_to_csv(df, Path(out_dir) / f"{name}.csv")
    data = store.load("steady_model.npz", count=False)["model"].tobytes()
    model = romkit.load(io.BytesIO(data), expected=register_model_types())
    return tables, model
