"""Bad inputs give a clear error or a right answer, nothing between.

Every public romkit estimator and function is called with a matrix of bad
inputs (NaN, inf, empty, wrong ndim, mismatched lengths, strings, complex,
bool, 1e+-300 scales, predict before fit, a feature-count change, lo > hi
bounds, wrong-typed parameters). A call passes when it either

* raises a ValueError / TypeError whose message comes from romkit (raised in
  romkit's code and quoting the argument with backticks or naming the romkit
  class), or scikit-learn's own input validation (``sklearn.utils.validation``,
  part of the estimator contract: "X has 3 features, but Kriging is
  expecting 2"), or
* returns a result whose arrays are finite and, where the bad input keeps the
  shapes, of the shape of the valid call's result.

A raw numpy / scipy / scikit-learn message, a LinAlgError from deep inside a
factorization, numpy's ComplexWarning, or a NaN / wrong-shaped result fails.
The second half checks the specific answers the matrix cannot (scale
invariance, constant outputs, ...).
"""

from __future__ import annotations

import dataclasses
import re
import traceback
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sklearn.exceptions import NotFittedError

import romkit
from romkit import CoKriging, Kriging, MultiFidelityPOD, PODBasis, PODSurrogate, SMTRegressor, utils
from romkit import sampling as smp
from romkit import validation as val
from romkit.dynamics import (
    EffectiveDynamics,
    KernelSurrogate,
    NonlinearCorrection,
    RegularizedVolterra,
    StepResponseModel,
    TimeVolterra,
    prior_covariance,
    segment_record,
)
from romkit.stability import (
    EDSD,
    SVMBoundary,
    arma_stability,
    check_bounds,
    companion_matrix,
    dmd_stability,
)

ROMKIT_DIR = str(Path(romkit.__file__).parent)
SKLEARN_VALIDATION = ("sklearn/utils/validation.py", "sklearn/utils/_param_validation.py")
ROMKIT_NAMES = {
    n for mod in (romkit, romkit.dynamics, romkit.stability) for n in mod.__all__ if n[:1].isupper()
}


# --------------------------------------------------------------------------
# the verdict on one call
# --------------------------------------------------------------------------
def _raised_in(exc: BaseException) -> str:
    tb = exc.__traceback__
    while tb.tb_next is not None:
        tb = tb.tb_next
    return tb.tb_frame.f_code.co_filename


def _clear(exc: BaseException) -> str | None:
    """``None`` if ``exc`` is a clear project error, else why not."""
    if isinstance(exc, NotFittedError):
        return None  # scikit-learn's check_is_fitted names the class: the contract
    if not isinstance(exc, ValueError | TypeError):
        return f"raised {type(exc).__name__}"
    where = _raised_in(exc)
    if any(where.endswith(s) for s in SKLEARN_VALIDATION):
        return None
    if not where.startswith(ROMKIT_DIR):
        return f"raised inside {where}"
    msg = str(exc)
    if type(exc).__module__.startswith(("numpy.linalg", "scipy.linalg")):
        return "a LinAlgError"
    if "`" in msg or any(re.search(rf"\b{n}\b", msg) for n in ROMKIT_NAMES):
        return None
    return "a message that names no argument"


def _arrays(result):
    """Every numeric array in a result (arrays, tuples, lists, dicts, dataclasses, frames)."""
    if isinstance(result, np.ndarray | np.generic | float | int):
        yield np.asarray(result)
    elif isinstance(result, pd.DataFrame | pd.Series):
        num = result.select_dtypes("number") if isinstance(result, pd.DataFrame) else result
        yield np.asarray(num, dtype=float)
    elif isinstance(result, list | tuple):
        for r in result:
            yield from _arrays(r)
    elif isinstance(result, dict):
        for r in result.values():
            yield from _arrays(r)
    elif dataclasses.is_dataclass(result):
        for f in dataclasses.fields(result):
            yield from _arrays(getattr(result, f.name))


def _shape(result):
    return [a.shape for a in _arrays(result)]


def _verdict(call, expected_shape=None) -> str | None:
    """Run ``call``; ``None`` when it gave a clear error or a finite (right-shaped) result."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            warnings.simplefilter("error", np.exceptions.ComplexWarning)
            result = call()
    except np.exceptions.ComplexWarning:
        return "complex input cast to real with only numpy's ComplexWarning"
    except Exception as exc:  # noqa: BLE001 - judged below
        why = _clear(exc)
        if why is None:
            return None
        last = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return f"{why}: {last[:200]}"
    for a in _arrays(result):
        if a.dtype.kind in "fc" and not np.all(np.isfinite(a)):
            return "a non-finite result without an error"
    if expected_shape is not None and _shape(result) != expected_shape:
        return f"a result of shapes {_shape(result)} instead of {expected_shape}"
    return None


# --------------------------------------------------------------------------
# the bad-input matrix
# --------------------------------------------------------------------------
def _with_entry(a, value):
    a = np.array(a, dtype=float)
    if a.size:
        a.flat[a.size // 2] = value
    return a


#: name -> (mutation, keeps the valid result's shape)
MUTATIONS = {
    "nan": (lambda a: _with_entry(a, np.nan), False),
    "inf": (lambda a: _with_entry(a, np.inf), False),
    "empty": (lambda a: np.asarray(a, dtype=float)[:0], False),
    "extra_axis": (lambda a: np.asarray(a, dtype=float)[None], False),
    "scalar": (lambda a: np.float64(1.5), False),
    "one_row_less": (lambda a: np.asarray(a, dtype=float)[:-1], False),
    "strings": (lambda a: np.full(np.shape(a), "a"), False),
    "complex": (lambda a: np.asarray(a, dtype=float) + 1j, False),
    "bool": (lambda a: np.asarray(a, dtype=float) > np.median(a), False),
    "scale_1e300": (lambda a: np.asarray(a, dtype=float) * 1e300, True),
    "scale_1e-300": (lambda a: np.asarray(a, dtype=float) * 1e-300, True),
    # a list of rows is a list of one-sample signals for the dynamic models: shape not kept
    "list": (lambda a: np.asarray(a, dtype=float).tolist(), False),
    "dict": (lambda a: {"a": 1}, False),
    "none": (lambda a: None, False),
}

RNG = np.random.default_rng(0)
X = RNG.random((10, 2))
Y1 = np.sin(3 * X[:, 0]) + X[:, 1]
Y2 = np.column_stack([Y1, X[:, 0] ** 2 - X[:, 1]])
XT = RNG.random((4, 2))
FIELDS = np.column_stack([np.sin(k * X[:, 0]) + k * X[:, 1] for k in range(1, 7)])
U = RNG.standard_normal((64, 1))
H = np.cumsum(0.5 * 0.7 ** np.arange(12))[:, None, None]
LABELS = (X[:, 0] + X[:, 1] > 1.0).astype(int)
BOUNDS = np.array([[0.0, 1.0], [0.0, 1.0]])
RESP = np.exp(-0.3 * np.arange(80) * 0.1) * np.cos(2.0 * np.arange(80) * 0.1)
SNAP = np.column_stack([RESP, np.roll(RESP, 3)])
ERRORS = RNG.lognormal(size=12)


# one optimizer start keeps the matrix fast (the inputs are what is tested)
def _kriging(X, y, XT):
    return Kriging(n_starts=1).fit(X, y).predict(XT, return_std=True)


def _cokriging(Xc, yc, Xe, ye, XT):
    return CoKriging(n_starts=1).fit(Xc, yc, Xe, ye).predict(XT, return_std=True)


def _pod(X, Y, XT):
    return PODSurrogate(regressor=Kriging(n_starts=1)).fit(X, Y).predict(XT)


def _mfpod(Xc, Pc, Xe, Pe, XT):
    # one start, recursive rho: the matrix checks input handling, not the fit (fast)
    mf = MultiFidelityPOD(cokriging=CoKriging(rho="mle", n_starts=1))
    return mf.fit(Xc, Pc, Xe, Pe).predict(XT)


def _basis(P, Q):
    return PODBasis(n_components=3).fit(P).transform(Q)


def _smt(X, y, XT):
    return SMTRegressor("RBF").fit(X, y).predict(XT)


def _ks(C, K, CT):
    return KernelSurrogate(Kriging(n_starts=1)).fit(C, K).predict_kernels(CT)


def _srm(H, u):
    return StepResponseModel(H).fit().predict(u)


def _ncf(H, u):
    lin = StepResponseModel(H).fit()
    return NonlinearCorrection(lin, lambda v: 1.2 * v).fit().predict(u)


def _tv(k1, u):
    return TimeVolterra(k1).fit().predict(u)


def _rv(u, y, ut):
    return RegularizedVolterra(memory=8).fit(u, y).predict(ut)


def _from_data(u, y, ut):
    return StepResponseModel.from_data(u, y, memory=8).predict(ut)


def _ed(U, Y, ut):
    return EffectiveDynamics(order=1).fit(U, Y).predict(ut)


def _svm(X, labels, XT):
    return SVMBoundary(bounds=BOUNDS).fit(X, labels).predict(XT)


def _edsd(bounds):
    res = EDSD(bounds, max_samples=6, n_convergence=100, random_state=0).run(
        lambda x: int(x[0, 0] > 0.5 * (bounds[0][0] + bounds[0][1]))
    )
    return res.X


def _loo(X, y):
    return val.leave_one_out(Kriging(n_starts=1), X, y).predictions


U_TRAIN = [RNG.standard_normal((32, 1)) for _ in range(12)]
_TRUE = StepResponseModel(H, kind="step").fit()
Y_TRAIN = [_TRUE.predict(u) for u in U_TRAIN]
Y_LONG = _TRUE.predict(U)

#: name -> (function, valid arguments)
CASES = {
    "Kriging": (_kriging, {"X": X, "y": Y2, "XT": XT}),
    "CoKriging": (
        _cokriging,
        {"Xc": X, "yc": Y1 + 0.2 * X[:, 0], "Xe": X[:6], "ye": Y1[:6], "XT": XT},
    ),
    "PODSurrogate": (_pod, {"X": X, "Y": FIELDS, "XT": XT}),
    "MultiFidelityPOD": (
        _mfpod,
        {"Xc": X, "Pc": FIELDS * 1.1 + 0.1, "Xe": X[:7], "Pe": FIELDS[:7], "XT": XT},
    ),
    "PODBasis": (_basis, {"P": FIELDS, "Q": FIELDS[:3]}),
    "SMTRegressor": (_smt, {"X": X, "y": Y1, "XT": XT}),
    "KernelSurrogate": (_ks, {"C": X, "K": FIELDS[:, :, None, None], "CT": XT}),
    "StepResponseModel": (_srm, {"H": H, "u": U}),
    "NonlinearCorrection": (_ncf, {"H": H, "u": U}),
    "TimeVolterra": (_tv, {"k1": np.diff(H, axis=0, prepend=0.0), "u": U}),
    "RegularizedVolterra": (_rv, {"u": U, "y": Y_LONG, "ut": U[:20]}),
    "StepResponseModel.from_data": (_from_data, {"u": U, "y": Y_LONG, "ut": U[:20]}),
    "EffectiveDynamics": (_ed, {"U": np.stack(U_TRAIN), "Y": np.stack(Y_TRAIN), "ut": U[:32]}),
    "SVMBoundary": (_svm, {"X": X, "labels": LABELS, "XT": XT}),
    "EDSD": (_edsd, {"bounds": BOUNDS}),
    "arma_stability": (lambda y, dt: arma_stability(y, dt), {"y": RESP, "dt": 0.1}),
    "dmd_stability": (lambda X, dt: dmd_stability(X, dt), {"X": SNAP, "dt": 0.1}),
    "companion_matrix": (companion_matrix, {"ar_params": np.array([1.5, -0.7])}),
    "check_bounds": (check_bounds, {"bounds": BOUNDS}),
    "leave_one_out": (_loo, {"X": X, "y": Y1}),
    "normalized_l2_error": (val.normalized_l2_error, {"y_true": FIELDS, "y_pred": FIELDS + 0.1}),
    "relative_error_percent": (
        val.relative_error_percent,
        {"y_true": FIELDS, "y_pred": FIELDS + 0.1},
    ),
    "relative_error": (val.relative_error, {"y_true": FIELDS, "y_pred": FIELDS + 0.1}),
    "mae_peak_to_peak": (val.mae_peak_to_peak, {"y_true": FIELDS, "y_pred": FIELDS + 0.1}),
    "bootstrap_median_ci": (
        lambda errors: val.bootstrap_median_ci(errors, n_resamples=200),
        {"errors": ERRORS},
    ),
    "latin_hypercube": (lambda bounds: smp.latin_hypercube(5, bounds), {"bounds": BOUNDS}),
    "halton": (lambda bounds: smp.halton(5, bounds), {"bounds": BOUNDS}),
    "scale_to_bounds": (smp.scale_to_bounds, {"U": X, "bounds": BOUNDS}),
    "scale_from_bounds": (smp.scale_from_bounds, {"X": X, "bounds": BOUNDS}),
    "polar_to_cartesian": (smp.polar_to_cartesian, {"radius": X[:, 0], "angle": X[:, 1]}),
    "cartesian_to_polar": (smp.cartesian_to_polar, {"x": X[:, 0], "y": X[:, 1]}),
    "spherical_to_cartesian": (
        smp.spherical_to_cartesian,
        {"radius": X[:, 0], "theta": 90 * X[:, 1], "phi": 90 * X[:, 0]},
    ),
    "cartesian_to_spherical": (
        smp.cartesian_to_spherical,
        {"x": X[:, 0], "y": X[:, 1], "z": X[:, 0] - X[:, 1]},
    ),
    "segment_record": (lambda u, y: segment_record(u, y, length=16), {"u": U, "y": Y_LONG}),
    "check_array": (lambda value: utils.check_array(value, "value", ndim=2), {"value": X}),
}

#: slow fits left out of the default run's full matrix (their matrix runs with -m slow)
SLOW_CASES = {
    "EDSD",
    "EffectiveDynamics",
    "MultiFidelityPOD",
    "RegularizedVolterra",
    "SMTRegressor",
    "StepResponseModel.from_data",
}
#: what the default run gives the slow cases: the bad values checked before any fit
CORE_MUTATIONS = ("nan", "inf", "empty", "extra_axis", "strings", "complex", "dict")


def _valid_shape(name):
    fn, args = CASES[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _shape(fn(**args))


def _matrix_failures(name, mutations=MUTATIONS):
    fn, args = CASES[name]
    shape = _valid_shape(name)
    failures = []
    for arg in args:
        if not isinstance(args[arg], np.ndarray):
            continue
        for mname, (mutate, keeps_shape) in mutations.items():
            bad = dict(args)
            bad[arg] = mutate(args[arg])
            why = _verdict(lambda b=bad: fn(**b), shape if keeps_shape else None)
            if why is not None:
                failures.append(f"{name}({arg}={mname}): {why}")
    return failures


FAST = sorted(set(CASES) - SLOW_CASES)


@pytest.mark.parametrize("name", FAST)
def test_bad_input_matrix(name):
    failures = _matrix_failures(name)
    assert not failures, "\n".join(failures)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SLOW_CASES))
def test_bad_input_matrix_slow_cases(name):
    failures = _matrix_failures(name)
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("name", sorted(SLOW_CASES))
def test_bad_input_matrix_slow_cases_core(name):
    """The slow cases with the bad values that must be refused before any fitting."""
    core = {k: MUTATIONS[k] for k in CORE_MUTATIONS}
    failures = _matrix_failures(name, core)
    assert not failures, "\n".join(failures)


# --------------------------------------------------------------------------
# estimators: predict before fit, feature count change, bad parameters
# --------------------------------------------------------------------------
FITS = {
    Kriging: (lambda m: m.fit(X, Y1), lambda m, x: m.predict(x)),
    CoKriging: (lambda m: m.fit(X, Y1 + 0.2 * X[:, 0], X[:6], Y1[:6]), lambda m, x: m.predict(x)),
    PODSurrogate: (lambda m: m.fit(X, FIELDS), lambda m, x: m.predict(x)),
    SVMBoundary: (lambda m: m.fit(X, LABELS), lambda m, x: m.predict(x)),
    KernelSurrogate: (
        lambda m: m.fit(X, FIELDS[:, :, None, None]),
        lambda m, x: m.predict_kernels(x),
    ),
}


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
@pytest.mark.parametrize("cls", list(FITS), ids=lambda c: c.__name__)
def test_predict_before_fit_and_feature_count_change(cls):
    fit, predict = FITS[cls]
    with pytest.raises(NotFittedError, match=cls.__name__):
        predict(cls(), XT)
    model = fit(cls())
    for bad in (XT[:, :1], np.column_stack([XT, XT[:, 0]])):
        why = _verdict(lambda b=bad: predict(model, b))
        assert why is None, why
        with pytest.raises(ValueError):
            predict(model, bad)


BAD_PARAMETER_VALUES = ["nonsense", np.nan, -1, 1e300, True, [1, 2, 3], {"a": 1}]


@pytest.mark.parametrize("cls", list(FITS), ids=lambda c: c.__name__)
def test_bad_parameters_are_named(cls):
    fit, predict = FITS[cls]
    failures = []
    for param in cls().get_params(deep=False):
        for value in BAD_PARAMETER_VALUES:
            model = cls(**{param: value})
            why = _verdict(lambda m=model: predict(fit(m), XT))
            if why is not None:
                failures.append(f"{cls.__name__}({param}={value!r}): {why}")
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize(
    "call",
    [
        lambda: Kriging().fit(X, Y1).predict(XT, return_std="no"),
        lambda: CoKriging().fit(X, Y1 + X[:, 0], X[:6], Y1[:6]).predict(XT, return_std="yes"),
        lambda: arma_stability(RESP, 0.1, remove_mean="yes"),
        lambda: smp.halton(4, BOUNDS, scramble="x"),
        lambda: utils.check_positive(1.0, "a", strict="x"),
        lambda: EffectiveDynamics().fit(np.stack(U_TRAIN), np.stack(Y_TRAIN)).predict(U, causal=1),
        lambda: utils.atomic_write_json("unused.json", {"a": 1}, allow_nan="yes"),
    ],
    ids=["return_std", "cokriging_std", "remove_mean", "scramble", "strict", "causal", "nan"],
)
@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_boolean_flags_accept_bool_only(call):
    with pytest.raises(ValueError, match="must be (a bool|True or False)"):
        call()


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: PODSurrogate(regressor="kriging").fit(X, FIELDS), "`regressor` parameter of PODS"),
        (lambda: PODSurrogate(regressor=Kriging).fit(X, FIELDS), "a class; pass an instance"),
        (lambda: KernelSurrogate(regressor=3).fit(X, FIELDS), "`regressor` parameter of Kernel"),
        (lambda: val.leave_one_out(np.mean, X, Y1), "`estimator` must be"),
        (lambda: val.leave_one_out(Kriging(), X, Y1, executor="x"), "`executor` must be"),
        (lambda: val.leave_one_out(Kriging(), X, Y1, progress=1), "`progress` must be"),
        (lambda: utils.executor_map(abs, [1], executor=4), "`executor` must be"),
        (lambda: utils.executor_map(abs, [1], progress="x"), "`progress` must be"),
        (lambda: EDSD(BOUNDS).run(abs, executor=object()), "`executor` parameter of EDSD"),
        (lambda: EDSD(BOUNDS).run(abs, progress=3), "`progress` parameter of EDSD"),
        (lambda: SMTRegressor(options="x").fit(X, Y1), "'options' parameter of SMTRegressor"),
        (lambda: SMTRegressor(options={"nope": 1}).fit(X, Y1), "not valid for SMT's KRG"),
    ],
)
def test_non_estimators_executors_callables_and_options_are_named(call, pattern):
    with pytest.raises((TypeError, ValueError), match=pattern):
        call()


# --------------------------------------------------------------------------
# specific answers
# --------------------------------------------------------------------------
SCALES = [1e-300, 1e-160, 1e-12, 1e-6, 1e6, 1e160, 1e300]


@pytest.mark.parametrize(
    ("how", "scale"),
    [("from_data", s) for s in SCALES]
    + [("regularized", 1e-160)]
    + [pytest.param("regularized", s, marks=pytest.mark.slow) for s in SCALES if s != 1e-160],
)
def test_volterra_fits_are_scale_invariant(how, scale):
    """A fit of (s u, s y) predicts s times the fit of (u, y) (was 65 % off at 1e-12)."""
    rng = np.random.default_rng(1)
    u = rng.standard_normal((400, 1))
    h = 0.5 * 0.8 ** np.arange(20)
    y = np.convolve(u[:, 0], h)[:400, None] + 0.01 * rng.standard_normal((400, 1))
    ut = rng.standard_normal((100, 1))
    if how == "from_data":

        def run(s):
            return StepResponseModel.from_data(s * u, s * y, memory=20).predict(s * ut)
    else:

        def run(s):
            model = RegularizedVolterra(order=2, memory=12, memory2=4)
            return model.fit(s * u, s * (y + 0.1 * u**2)).predict(s * ut)

    ref = run(1.0)
    got = run(scale)
    assert np.all(np.isfinite(got))
    # the fits differ only by the optimizer's tolerance (data scaled by powers of two)
    np.testing.assert_allclose(got / scale, ref, rtol=0, atol=1e-4 * np.max(np.abs(ref)))


def test_regularized_volterra_hyperparameters_are_in_data_units():
    rng = np.random.default_rng(2)
    u = rng.standard_normal((300, 1))
    y = np.convolve(u[:, 0], 0.8 ** np.arange(10))[:300, None]
    y = y + 0.05 * rng.standard_normal((300, 1))
    a = RegularizedVolterra(memory=10).fit(u, y)
    b = RegularizedVolterra(memory=10).fit(4.0 * u, 8.0 * y)
    np.testing.assert_allclose(b.kernel1_, 2.0 * a.kernel1_, rtol=1e-4, atol=1e-6)
    ha, hb = a.hyperparameters_[0], b.hyperparameters_[0]
    assert hb["sigma2"] == pytest.approx(64 * ha["sigma2"], rel=1e-4)
    assert hb["c1"] == pytest.approx(4 * ha["c1"], rel=1e-3)
    n = b.neg_log_marginal_[0] - a.neg_log_marginal_[0]
    assert n == pytest.approx((300 - 9) * np.log(8.0), rel=1e-6)


@pytest.mark.parametrize("scale", [1e160, 1e-160, 1e300, 1e-300])
def test_metrics_at_extreme_scales(scale):
    t = np.array([[1.0, 2.0, -2.0], [0.5, 0.0, 1.0]])
    p = t * 1.01 + 0.003
    ref = val.normalized_l2_error(t, p)
    np.testing.assert_allclose(val.normalized_l2_error(t * scale, p * scale), ref, rtol=1e-12)
    np.testing.assert_allclose(val.relative_error_percent(t * scale, p * scale), 100 * ref)
    assert np.all(val.normalized_l2_error(t * scale, p * scale) > 0)


def test_metrics_refuse_an_overflowing_difference_and_a_negative_reference():
    with pytest.raises(ValueError, match="`y_pred - y_true` overflows"):
        val.normalized_l2_error([1.7e308], [-1.7e308])
    with pytest.raises(ValueError, match="`reference` must be > 0"):
        val.relative_error([1.0, 2.0], [1.1, 2.1], reference=-1)


@pytest.mark.parametrize("scale", [1e-300, 1e-200, 1e200, 1e300])
def test_cartesian_to_spherical_at_extreme_scales(scale):
    x, y, z = np.array([1.0, 0.0, -2.0]), np.array([1.0, 3.0, 0.5]), np.array([1.0, -1.0, 0.0])
    r, t, p = smp.cartesian_to_spherical(x, y, z)
    rs, ts, ps = smp.cartesian_to_spherical(x * scale, y * scale, z * scale)
    np.testing.assert_allclose(rs, r * scale, rtol=1e-14)
    np.testing.assert_allclose(ts, t, rtol=1e-14)
    np.testing.assert_allclose(ps, p, rtol=1e-12)
    # ordinary inputs: the same numbers as the plain formula
    assert np.array_equal(r, np.sqrt(x * x + y * y + z * z))


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"lam": -0.5}, "`lam` parameter of prior_covariance"),
        ({"lam": np.nan}, "`lam` parameter"),
        ({"lam": 1.5}, r"range \(0, 1\]"),
        ({"M": 0}, "`M` parameter"),
        ({"M": 2.5}, "`M` parameter"),
        ({"prior": "xx"}, "`prior` parameter"),
        ({"prior": "dc", "rho": 2.0}, "`rho` parameter"),
    ],
)
def test_prior_covariance_checks_its_arguments(kwargs, pattern):
    args = {"prior": "tc", "M": 5, "lam": 0.9, **kwargs}
    with pytest.raises(ValueError, match=pattern):
        prior_covariance(**args)


@pytest.mark.parametrize("prior", ["tc", "dc", "ridge"])
def test_prior_covariance_is_a_covariance(prior):
    K = prior_covariance(prior, 8, 0.7, 0.5)
    assert np.allclose(K, K.T) and np.linalg.eigvalsh(K).min() > 0


def test_kriging_predicts_constant_outputs_as_constants():
    Y = np.column_stack([np.full(10, 3.0), Y1, np.zeros(10), Y2[:, 1]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning about the constant columns
        model = Kriging().fit(X, Y)
        mean, std = model.predict(XT, return_std=True)
    assert np.all(mean[:, 0] == 3.0) and np.all(mean[:, 2] == 0.0)
    assert np.all(std[:, [0, 2]] == 0.0)
    assert np.all(model.loo_predict()[:, 0] == 3.0)
    # the varying columns get the fit without the constant ones (to the optimizer's
    # tolerance: the column means of a wider array may differ in the last bit)
    ref = Kriging().fit(X, Y[:, [1, 3]])
    np.testing.assert_allclose(model.theta_, ref.theta_, rtol=1e-3)
    m2, s2 = ref.predict(XT, return_std=True)
    np.testing.assert_allclose(mean[:, [1, 3]], m2, rtol=1e-4, atol=1e-9)
    np.testing.assert_allclose(std[:, [1, 3]], s2, rtol=1e-3, atol=1e-9)
    # every column constant (and a 1-D constant y): the constant, zero std
    m, s = Kriging().fit(X, np.full(10, -2.0)).predict(XT, return_std=True)
    assert np.all(m == -2.0) and np.all(s == 0.0)


def test_kernel_surrogate_accepts_strictly_proper_systems():
    """Step kernels whose first sample is zero at every condition (a strictly proper system)."""
    K = FIELDS[:, :, None, None].copy()
    K[:, 0] = 0.0
    ks = KernelSurrogate().fit(X, K)
    pred = ks.predict_kernels(XT)
    assert pred.shape == (4, 6, 1, 1) and np.all(pred[:, 0] == 0.0)
    assert np.all(np.isfinite(ks.loo().predictions))


def test_model_at_takes_exactly_one_condition():
    ks = KernelSurrogate().fit(X, FIELDS[:, :, None, None])
    assert ks.model_at(XT[0]).step_responses.shape == (6, 1, 1)
    assert ks.model_at(XT[:1]).step_responses.shape == (6, 1, 1)
    for bad in ([0.1, 0.2, 0.3], XT[:2], [0.5]):
        with pytest.raises(ValueError, match="`condition` must be one condition with 2"):
            ks.model_at(bad)


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_kernel_surrogate_and_cokriging_keep_feature_names():
    cols = ["mach", "altitude"]
    df = pd.DataFrame(X, columns=cols)
    ks = KernelSurrogate().fit(df, FIELDS[:, :, None, None])
    assert list(ks.feature_names_in_) == cols and ks.n_features_in_ == 2
    ck = CoKriging().fit(X, Y1 + 0.2 * X[:, 0], df.iloc[:6], Y1[:6])
    assert list(ck.feature_names_in_) == cols
    with pytest.raises(ValueError, match="feature names"):
        ck.predict(pd.DataFrame(XT, columns=["a", "b"]))
    with pytest.raises(ValueError, match="feature names"):
        ks.predict_kernels(pd.DataFrame(XT, columns=["a", "b"]))


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: EDSD(BOUNDS, min_samples=50, max_samples=10).run(abs), "`min_samples`.*<= `max"),
        (lambda: SVMBoundary().fit(X, np.array(["a", "b"] * 5)), "Map string labels to 0 and 1"),
        (lambda: SVMBoundary(bounds=BOUNDS).fit(X + 5, LABELS), "lie outside `bounds`"),
        (lambda: val.relative_error(Y1, Y1 * 1.1, reference=-1), "`reference` must be > 0"),
        (
            lambda: utils.atomic_write_json("unused.json", {"a": [1.0, np.nan]}),
            r"`obj\['a'\]\[1\]` is not finite",
        ),
        (lambda: CoKriging(theta_bounds=(-1, 2)).fit(X, Y1, X[:6], Y1[:6]), "of CoKriging must"),
        (lambda: CoKriging(theta_cheap=-1.0).fit(X, Y1, X[:6], Y1[:6]), "`theta_cheap` param"),
        (lambda: SVMBoundary(C=-1).fit(X, LABELS), "parameter of SVMBoundary"),
    ],
)
def test_specific_errors(call, pattern, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=pattern):
        call()
    assert not (tmp_path / "unused.json").exists()


def test_json_with_allow_nan_writes_python_json(tmp_path):
    import json

    p = utils.atomic_write_json(tmp_path / "a.json", {"a": float("nan")}, allow_nan=True)
    assert np.isnan(json.loads(p.read_text())["a"])


@pytest.mark.parametrize(
    "call",
    [
        lambda: CoKriging().fit(X + 0j, Y1, X[:6], Y1[:6]),
        lambda: StepResponseModel(H + 1j).fit(),
        lambda: StepResponseModel(H).fit().predict(U + 1j),
        lambda: EffectiveDynamics().fit([u + 1j for u in U_TRAIN], Y_TRAIN),
        lambda: arma_stability(RESP + 1j, 0.1),
        lambda: dmd_stability(SNAP + 1j, 0.1),
        lambda: val.bootstrap_median_ci(ERRORS + 1j),
        lambda: val.normalized_l2_error(FIELDS, FIELDS + 1j),
        lambda: Kriging().fit(X, Y1 + 1j),
        lambda: utils.check_array([1.0, 2 + 1j], "value"),
    ],
)
def test_complex_input_is_refused_naming_the_argument(call):
    with warnings.catch_warnings():
        warnings.simplefilter("error", np.exceptions.ComplexWarning)
        with pytest.raises(ValueError, match=r"`[\w\[\]']+` must be real"):
            call()
