"""Study ``msd``: dissertation Sec. 6.3, the nonlinear mass-spring-damper benchmark.

``fsji reproduce msd [--quick]`` writes, into the output folder,

* system tables (Table 6.10, Figs. 6.10-6.14): ``table_6_10_system.csv``, ``steady_state.csv``,
  ``unit_responses.csv``, ``volterra_kernel.csv``, ``step_variation.csv``,
  ``integrator_error.csv``;
* for the three cases (A0, A1) = (0.1, 0.2), (0.5, 1.0), (1.0, 2.0), the
  relative error of the seven models of Table 6.11 on every test signal
  (``errors.csv``: case, A0, A1, model, signal, error), its ``summary.csv``
  (median and quartiles) and the time histories of the first test signal
  (``time_histories.csv``, Figs. 6.15-6.17, 6.19-6.21, 6.23-6.25);
* the figures, drawn by :mod:`paper_figures.msd` from those CSV files.

Each (case, model group) pair is one task run through the executor (EDC and
EDVC share the fit of ED and EDV); its result is cached (verified, per settings:
:class:`~fsji_cases.studies._resume.PieceStore`) in ``out_dir/cache/`` as soon as
it finishes, so a rerun after an interruption only runs what is missing. Every
choice of signal length, rates and counts is in :class:`fsji_cases.msd.MSDStudyConfig`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.msd import MSDStudyConfig, MSDSystem, force_signals, record_mae_peak_to_peak
from fsji_cases.studies._resume import PieceStore
from romkit.dynamics import (
    NARX,
    EffectiveDynamics,
    NonlinearCorrection,
    StepResponseModel,
    TimeVolterra,
)
from romkit.utils import atomic_to_csv

DESCRIPTION = (
    "Sec. 6.3: nonlinear mass-spring-damper, seven dynamic models of Table 6.11 "
    "(CV, NCF, Vol, ED, EDC, EDV, EDVC) and NARX beside them, Figs. 6.10-6.26"
)
SOURCE = "our simulation of the Sec. 6.3 system (no CFD involved)"
RUN_TIME = ("~20 s", "~15 s idle, ~6 min on a loaded machine")
CAPTIONS = {
    "fig_6_10_*": "steady-state displacement vs force, nonlinear and linear spring",
    "fig_6_11_*": "impulse and step responses, Euler and RK4",
    "fig_6_12_*": "second-order Volterra kernel",
    "fig_6_13_*": "step responses for varying step size and initial condition",
    "fig_6_14_*": "range of linearity of the spring",
    "fig_*_force_*": "force input of the first test signal of a case",
    "fig_*_models_*": "CV, NCF, Vol, ED, EDV against the reference on one test signal",
    "fig_*_corrected_*": "steady-state corrected EDC, EDVC against the reference",
    "fig_*_errors_*": "relative error of the seven models over the test signals",
    "summary.csv": "median, quartiles and rank of each model's error per case (Table 6.11; "
    "rank_with_narx ranks NARX beside the seven)",
    "errors.csv": "relative error per case, model and test signal",
    "high_frequency.csv": "power above 4 f relative to the reference (NCF's added content)",
    "ed_processing.csv": "linear ED on the linear spring for each processing option",
    "time_histories.csv": "force, reference and model predictions of the first test signal",
    "table_6_10_*": "properties of the mass-spring-damper system (Table 6.10)",
    "*.csv": "system characterisation data behind Figs. 6.10-6.14",
}

#: Table 6.11, in the dissertation's order.
MODELS = ("CV", "NCF", "Vol", "ED", "EDC", "EDV", "EDVC")
TIME_DOMAIN = ("CV", "NCF", "Vol")
#: Beyond Table 6.11: polynomial NARX with output feedback, ranked beside the seven
#: (``rank_with_narx`` in ``summary.csv``; ``rank`` stays the Table 6.11 ranking).
EXTRA_MODELS = ("NARX",)
#: NARX settings: the documented choice for a cubic restoring force (three output and
#: input lags, degree 3), identified on the same 500 Hz training signals as ED / EDV
NARX_SETTINGS = {"ylag": 3, "ulag": 3, "degree": 3}

__all__ = [
    "DESCRIPTION",
    "EXTRA_MODELS",
    "GROUPS",
    "MODELS",
    "NARX_SETTINGS",
    "CaseModelResult",
    "case_signals",
    "run",
    "run_case_models",
    "settings",
]


def settings(quick: bool) -> MSDStudyConfig:
    """Return the study's :class:`~fsji_cases.msd.MSDStudyConfig` (``quick``: fewer signals)."""
    config = MSDStudyConfig()
    return config.quick() if quick else config


# ---------------------------------------------------------------------------
# signals and reference solutions
# ---------------------------------------------------------------------------
def case_signals(config: MSDStudyConfig, case_index: int, split: str, n: int | None = None):
    """Force histories of one case at the integration step (Eq. 6.4).

    Signal ``i`` of a split is drawn from its own child seed
    ``SeedSequence([seed, case_index, split_id]).spawn(...)[i]``, so the first
    ``n`` signals do not depend on how many are drawn (``--quick`` uses a prefix
    of the full study's signals).

    Parameters
    ----------
    config : MSDStudyConfig
    case_index : int
        Index into ``config.cases``.
    split : {"train", "test"}
    n : int, optional
        Number of signals; default ``config.n_train`` or ``config.n_test``.

    Returns
    -------
    numpy.ndarray, shape (n, config.n_steps)
    """
    if split not in ("train", "test"):
        raise ValueError(f"`split` must be 'train' or 'test'; got {split!r}.")
    if n is None:
        n = config.n_train if split == "train" else config.n_test
    A0, A1 = config.cases[case_index]
    children = np.random.SeedSequence([config.seed, case_index, 0 if split == "train" else 1])
    rows = [
        force_signals(
            1,
            config.n_steps,
            config.dt,
            A0=A0,
            A1=A1,
            frequency=config.system.frequency,
            n_components=config.n_components,
            rng=np.random.default_rng(child),
        )[0]
        for child in children.spawn(n)
    ]
    return np.stack(rows)


def _reference(config: MSDStudyConfig, force):
    """Simulate the reference (Ref) and sample it at the analysis rate."""
    eta = config.system.simulate(force, config.dt, method=config.method)
    return eta[:, :: config.decimation]


@dataclass(frozen=True)
class _SteadyModel:
    """Steady-state model for NCF / EDC / EDVC: the exact static solution."""

    system: MSDSystem

    def __call__(self, u):
        return self.system.steady_state(np.asarray(u, dtype=float))

    def predict(self, u):
        return self(u)


# ---------------------------------------------------------------------------
# one (case, model group) task
# ---------------------------------------------------------------------------
#: Models identified together: EDC / EDVC share the kernels of ED / EDV (the
#: steady-state correction acts on the prediction only), so each pair is one fit.
GROUPS = (("CV",), ("NCF",), ("Vol",), ("ED", "EDC"), ("EDV", "EDVC"), ("NARX",))


@dataclass(frozen=True)
class _Task:
    config: MSDStudyConfig
    case_index: int
    models: tuple


@dataclass(frozen=True)
class CaseModelResult:
    """Errors and test predictions of one model on one case.

    Attributes
    ----------
    case_index : int
    model : str
    errors : numpy.ndarray, shape (n_test,)
        Relative error (MAE / peak-to-peak of Ref) per test signal.
    predictions : numpy.ndarray, shape (n_test, n_samples)
        Predicted displacement at the analysis rate.
    """

    case_index: int
    model: str
    errors: np.ndarray
    predictions: np.ndarray


def _time_domain_model(config: MSDStudyConfig, model: str):
    simulate = config.system.simulator(config.dt, config.method)
    if model == "Vol":
        return TimeVolterra.from_simulator(
            simulate, config.n_steps, config.dt, amplitude=config.impulse_amplitude
        )
    est = StepResponseModel.from_simulator(
        simulate,
        u_ref=[0.0],
        step_sizes=[config.step_size],
        n_steps=max(config.n_steps, config.step_kernel_steps),
        dt=config.dt,
    )
    if model == "NCF":
        est = NonlinearCorrection(est, _SteadyModel(config.system)).fit()
    return est


def _effective_dynamics(config: MSDStudyConfig, case_index: int, order: int):
    """Fit ED (order 1) or EDV (order 2) on the case's training signals (500 Hz)."""
    force_train = case_signals(config, case_index, "train")
    y_train = _reference(config, force_train)
    u_train = force_train[:, :: config.decimation]
    est = EffectiveDynamics(
        order=order,
        kernel=config.ed_kernel,
        ridge=config.ridge,
        tail=config.ed_tail,
        n_freq=config.ed_n_freq if order == 2 else None,
        dt=config.sample_dt,
        causal=False,  # the dissertation's settings (romkit's defaults are for measured data)
        offset=None,
    )
    return est.fit(list(u_train[:, :, None]), list(y_train[:, :, None]))


def _narx(config: MSDStudyConfig, case_index: int):
    """Fit NARX (:data:`NARX_SETTINGS`) on the case's training signals (500 Hz)."""
    force_train = case_signals(config, case_index, "train")
    y_train = _reference(config, force_train)
    u_train = force_train[:, :: config.decimation]
    return NARX(**NARX_SETTINGS).fit(list(u_train[:, :, None]), list(y_train[:, :, None]))


def run_case_models(task: _Task) -> list[CaseModelResult]:
    """Identify one model group for one case and evaluate it on the test signals.

    Module level (picklable) so that process and Dask executors can run it.

    Returns
    -------
    list of CaseModelResult
        One per model of ``task.models``.
    """
    config, dec = task.config, task.config.decimation
    force_test = case_signals(config, task.case_index, "test")
    ref = _reference(config, force_test)
    preds: dict[str, np.ndarray] = {}
    first = task.models[0]
    if first == "NARX":
        # free run from rest (every signal starts at rest, as for the other models)
        est = _narx(config, task.case_index)
        preds[first] = np.stack(
            [np.asarray(est.predict(u[:, None]))[:, 0] for u in force_test[:, ::dec]]
        )
    elif first in TIME_DOMAIN:
        for model in task.models:
            est = _time_domain_model(config, model)
            preds[model] = np.stack(
                [np.asarray(est.predict(f[:, None]))[:, 0] for f in force_test]
            )[:, ::dec]
    else:
        est = _effective_dynamics(config, task.case_index, 2 if first.startswith("EDV") else 1)
        u_test = force_test[:, ::dec]
        for model in task.models:
            corrected = model in ("EDC", "EDVC")
            est.set_params(steady_model=_SteadyModel(config.system) if corrected else None)
            evaluate = est.predict_frequency if config.ed_prediction == "frequency" else est.predict
            preds[model] = np.stack([np.asarray(evaluate(u[:, None]))[:, 0] for u in u_test])
    out = []
    for model in task.models:
        pred = preds[model]
        if not np.all(np.isfinite(pred)):
            raise ValueError(
                f"Model {model} gave non-finite predictions for case "
                f"{config.cases[task.case_index]}."
            )
        errors = np.array([record_mae_peak_to_peak(r, p) for p, r in zip(pred, ref)])
        out.append(CaseModelResult(task.case_index, model, errors, pred))
    return out


# ---------------------------------------------------------------------------
# system tables (Figs. 6.10-6.14)
# ---------------------------------------------------------------------------
def system_tables(config: MSDStudyConfig) -> dict[str, pd.DataFrame]:
    """Tables of the system characterization, Figs. 6.10-6.14, plus integrator error."""
    s, dt = config.system, config.dt
    limit = s.linearity_limit(0.1)
    system = pd.DataFrame(
        [
            {"quantity": "frequency_hz", "value": s.frequency},
            {"quantity": "mass", "value": s.mass},
            {"quantity": "k0", "value": s.k0},
            {"quantity": "k2", "value": s.k2},
            {"quantity": "beta", "value": s.beta},
            {"quantity": "damping_ratio0", "value": s.damping_ratio0},
            {"quantity": "dt", "value": dt},
            {"quantity": "sample_dt", "value": config.sample_dt},
            {"quantity": "n_samples", "value": config.n_samples},
            {"quantity": "record_s", "value": config.n_samples * config.sample_dt},
            {"quantity": "n_train", "value": config.n_train},
            {"quantity": "n_test", "value": config.n_test},
            {"quantity": "linearity_limit_force", "value": limit},
        ]
    )

    F = np.linspace(-4.0, 4.0, 401)
    eta_nl, eta_lin = s.steady_state(F), s.linear_steady_state(F)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(F != 0, np.abs(eta_lin - eta_nl) / np.abs(eta_lin), 0.0)
    steady = pd.DataFrame(
        {
            "force": F,
            "eta_nonlinear": eta_nl,
            "eta_linear": eta_lin,
            "relative_difference": rel,
            "linear_range": np.abs(F) <= limit,
        }
    )

    n_unit = 1000
    t = np.arange(n_unit) * dt
    rows = []
    for method in ("euler", "rk4"):
        rows.append(
            pd.DataFrame(
                {
                    "t": t,
                    "kind": "impulse",
                    "method": method,
                    "response": s.impulse_response(
                        n_unit, config.impulse_amplitude, dt, method=method
                    ),
                }
            )
        )
        rows.append(
            pd.DataFrame(
                {
                    "t": t,
                    "kind": "step",
                    "method": method,
                    "response": s.step_response(n_unit, config.step_size, dt, method=method),
                }
            )
        )
    unit = pd.concat(rows, ignore_index=True)

    rows = []
    for step in (0.001, 0.1, 0.5, 1.0, 2.0, 4.0):
        rows.append(
            pd.DataFrame(
                {
                    "kind": "step_size",
                    "value": step,
                    "step": step,
                    "t": t,
                    "response": s.step_response(n_unit, step, dt),
                }
            )
        )
    ic_step = 0.001
    for eta0 in (0.0, 0.5e-3, 1.0e-3, 1.5e-3, 2.0e-3):
        rows.append(
            pd.DataFrame(
                {
                    "kind": "initial_condition",
                    "value": eta0,
                    "step": ic_step,
                    "t": t,
                    "response": s.step_response(n_unit, ic_step, dt, eta0=eta0),
                }
            )
        )
    variation = pd.concat(rows, ignore_index=True)

    n_kernel = 200
    vol = TimeVolterra.from_simulator(
        s.simulator(dt, config.method), n_kernel, dt, amplitude=config.impulse_amplitude
    )
    h2 = np.asarray(vol.kernel2_).reshape(vol.kernel2_.shape[0], vol.kernel2_.shape[1], -1)[:, :, 0]
    rows = []
    for lag in range(0, 6):
        n = np.arange(lag, h2.shape[0])
        rows.append(
            pd.DataFrame({"lag": lag, "lag_s": lag * dt, "t": n * dt, "h2": h2[n, n - lag]})
        )
    kernel = pd.concat(rows, ignore_index=True)
    idx = np.arange(0, h2.shape[0], 4)
    t1, t2 = np.meshgrid(idx * dt, idx * dt, indexing="ij")
    kernel2d = pd.DataFrame(
        {"t1": t1.ravel(), "t2": t2.ravel(), "h2": h2[np.ix_(idx, idx)].ravel()}
    )

    rows = []
    for ci, (A0, A1) in enumerate(config.cases):
        force = case_signals(config, ci, "test")
        euler = s.simulate(force, dt, method="euler")
        rk4 = s.simulate(force, dt, method="rk4")
        errs = [record_mae_peak_to_peak(r, e) for e, r in zip(euler, rk4)]
        rows.append(
            {
                "case": ci,
                "A0": A0,
                "A1": A1,
                "median_error_euler_vs_rk4": np.median(errs),
                "max_error_euler_vs_rk4": np.max(errs),
            }
        )
    integ = pd.DataFrame(rows)
    return {
        "table_6_10_system": system,
        "steady_state": steady,
        "unit_responses": unit,
        "step_variation": variation,
        "volterra_kernel": kernel,
        "volterra_kernel_2d": kernel2d,
        "integrator_error": integ,
    }


def ed_processing_table(config: MSDStudyConfig, case_index: int = 0) -> pd.DataFrame:
    """Linear effective dynamics on the *linear* spring (k2 = 0) for each processing option.

    With ``k2 = 0`` the reference is exactly a convolution, so any error of ED
    comes from the identification itself: the record length, the Fig. 2.2
    output extension (``tail``) and the kernel type. CV is listed as the
    floor. ``settled`` appends a force-free stretch of 4 s to every training
    signal so the response decays inside the record and ``tail="zero"`` is
    exact (not the dissertation's setting).
    """
    lin = replace(config, system=replace(config.system, k2=0.0))
    dec = lin.decimation
    f_tr = case_signals(lin, case_index, "train")
    f_te = case_signals(lin, case_index, "test")
    ref = _reference(lin, f_te)
    rows = []

    def score(pred):
        return float(np.median([record_mae_peak_to_peak(r, p) for p, r in zip(pred, ref)]))

    cv = _time_domain_model(lin, "CV")
    rows.append(
        {
            "model": "CV",
            "kernel": "step",
            "tail": "-",
            "prediction": "time",
            "record": "0.4 s",
            "median_error": score(np.stack([cv.predict(f[:, None])[:, 0] for f in f_te])[:, ::dec]),
        }
    )
    y_tr = _reference(lin, f_tr)
    for kernel in ("step", "impulse"):
        for tail in ("mirror", "zero", "fit"):
            est = EffectiveDynamics(
                order=1, kernel=kernel, tail=tail, dt=lin.sample_dt, causal=False, offset=None
            )
            est.fit(list(f_tr[:, ::dec, None]), list(y_tr[:, :, None]))
            for how, fn in (("frequency", est.predict_frequency), ("time", est.predict)):
                pred = np.stack([fn(u[:, None])[:, 0] for u in f_te[:, ::dec]])
                rows.append(
                    {
                        "model": "ED",
                        "kernel": kernel,
                        "tail": tail,
                        "prediction": how,
                        "record": "0.4 s",
                        "median_error": score(pred),
                    }
                )
    quiet = np.zeros((f_tr.shape[0], int(round(4.0 / lin.dt))))
    f_long = np.hstack([f_tr, quiet])
    est = EffectiveDynamics(
        order=1, kernel="impulse", tail="zero", dt=lin.sample_dt, causal=False, offset=None
    )
    est.fit(list(f_long[:, ::dec, None]), list(_reference(lin, f_long)[:, :, None]))
    pred = np.stack([est.predict(u[:, None])[:, 0] for u in f_te[:, ::dec]])
    rows.append(
        {
            "model": "ED",
            "kernel": "impulse",
            "tail": "zero",
            "prediction": "time",
            "record": "0.4 s + 4 s settled",
            "median_error": score(pred),
        }
    )
    out = pd.DataFrame(rows)
    out.insert(0, "A1", config.cases[case_index][1])
    out.insert(0, "A0", config.cases[case_index][0])
    return out


# ---------------------------------------------------------------------------
# the study
# ---------------------------------------------------------------------------
def high_frequency_ratio(prediction, reference, config: MSDStudyConfig):
    """Power above 4 f (20 Hz) of each prediction over that of the reference.

    Quantifies the claim that NCF "adds high-frequency content that is not
    represented in the reference solution" (Sec. 6.3.2). Above 4 f the
    system filters the force by more than 20 dB, so a model that passes force
    content straight to the output (as the correction factor ``f_c(F(t))``
    of Eq. 2.6 does) shows a ratio > 1; 1 means the reference's content.

    Parameters
    ----------
    prediction, reference : array_like, shape (n_signals, n_samples)
    config : MSDStudyConfig

    Returns
    -------
    numpy.ndarray, shape (n_signals,)
    """
    p = np.atleast_2d(np.asarray(prediction, dtype=float))
    r = np.atleast_2d(np.asarray(reference, dtype=float))
    freq = np.fft.rfftfreq(p.shape[1], config.sample_dt)
    band = freq > 4.0 * config.system.frequency

    def power(x):
        x = x - x.mean(axis=1, keepdims=True)
        return (np.abs(np.fft.rfft(x, axis=1))[:, band] ** 2).sum(axis=1)

    return power(p) / power(r)


def _piece_name(case_index: int, models: tuple) -> str:
    return f"case{case_index}_{'+'.join(models)}.npz"


def _decode(data: dict, task: _Task) -> list[CaseModelResult] | None:
    """Return the results of ``task`` from its cached piece (``None``: it does not fit)."""
    try:
        out = [
            CaseModelResult(task.case_index, m, data[f"errors_{m}"], data[f"predictions_{m}"])
            for m in task.models
        ]
    except KeyError:
        return None
    if any(r.errors.shape != (task.config.n_test,) for r in out):
        return None
    return out


def run(
    out_dir: Path,
    *,
    quick: bool = False,
    executor=None,
    config: MSDStudyConfig | None = None,
) -> dict[str, pd.DataFrame]:
    """Run the Sec. 6.3 reproduction and write its tables and figures.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (created if needed).
    quick : bool, default False
        Use :meth:`MSDStudyConfig.quick` (fewer test signals, same code path).
    executor : concurrent.futures.Executor, optional
        Runs the (case, model) tasks; ``None`` runs them serially.
    config : MSDStudyConfig, optional
        Overrides the default configuration (tests use tiny ones).

    Returns
    -------
    dict of str to pandas.DataFrame
        The tables written as ``<name>.csv``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if config is None:
        config = settings(quick)
    elif quick:
        config = config.quick()
    store = PieceStore(out_dir, config)

    tables = system_tables(config)
    tables["ed_processing"] = ed_processing_table(config)

    tasks = [_Task(config, ci, group) for ci in range(len(config.cases)) for group in GROUPS]

    def encode(res: list[CaseModelResult], task: _Task) -> dict:
        arrays = {}
        for r in res:
            arrays[f"errors_{r.model}"] = r.errors
            arrays[f"predictions_{r.model}"] = r.predictions
        return arrays

    results: dict[tuple[int, str], CaseModelResult] = {}
    names = [_piece_name(task.case_index, task.models) for task in tasks]
    for res in store.map(
        run_case_models, tasks, names, executor, encode=encode, decode=_decode, desc="msd models"
    ):
        results.update({(r.case_index, r.model): r for r in res})

    rows, histories, hf_rows = [], [], []
    t = np.arange(config.n_samples) * config.sample_dt
    ref_test = [
        _reference(config, case_signals(config, ci, "test")) for ci in range(len(config.cases))
    ]
    for ci, (A0, A1) in enumerate(config.cases):
        force0 = case_signals(config, ci, "test", n=1)
        ref0 = _reference(config, force0)[0]
        base = {"case": ci, "A0": A0, "A1": A1, "signal": 0}
        histories.append(
            pd.DataFrame(
                {**base, "t": t, "series": "force", "value": force0[0, :: config.decimation]}
            )
        )
        histories.append(pd.DataFrame({**base, "t": t, "series": "Ref", "value": ref0}))
        for model in MODELS + EXTRA_MODELS:
            res = results[ci, model]
            rows.append(
                pd.DataFrame(
                    {
                        "case": ci,
                        "A0": A0,
                        "A1": A1,
                        "model": model,
                        "signal": np.arange(config.n_test),
                        "error": res.errors,
                    }
                )
            )
            hf_rows.append(
                pd.DataFrame(
                    {
                        "case": ci,
                        "A0": A0,
                        "A1": A1,
                        "model": model,
                        "signal": np.arange(config.n_test),
                        "hf_ratio": high_frequency_ratio(res.predictions, ref_test[ci], config),
                    }
                )
            )
            histories.append(
                pd.DataFrame({**base, "t": t, "series": model, "value": res.predictions[0]})
            )
    errors = pd.concat(rows, ignore_index=True)
    grouped = errors.groupby(["case", "A0", "A1", "model"], sort=False)["error"]
    summary = grouped.agg(
        n="count",
        median="median",
        q1=lambda e: e.quantile(0.25),
        q3=lambda e: e.quantile(0.75),
        mean="mean",
        max="max",
    ).reset_index()
    # rank: Table 6.11's seven models; rank_with_narx: with the models beyond it
    table = summary[summary.model.isin(MODELS)]
    summary["rank"] = table.groupby("case")["median"].rank(method="min").astype(int).astype("Int64")
    summary["rank_with_narx"] = summary.groupby("case")["median"].rank(method="min").astype(int)
    hf = pd.concat(hf_rows, ignore_index=True)
    hf_median = hf.groupby(["case", "model"])["hf_ratio"].median().rename("hf_ratio_median")
    summary = summary.merge(hf_median.reset_index(), on=["case", "model"], how="left")
    tables.update(
        errors=errors,
        summary=summary,
        high_frequency=hf,
        time_histories=pd.concat(histories, ignore_index=True),
    )

    for name, df in tables.items():
        atomic_to_csv(df, out_dir / f"{name}.csv")
    return tables
