"""romkit.save / romkit.load: versioned, pickle-free model files.

The round trips are generic: whatever fitted attributes an estimator has
(arrays, scalars, nested estimators), the loaded copy must have equal ones and
predict the same values bit for bit.
"""

import json
import zipfile

import numpy as np
import pytest

import romkit
from romkit import dynamics, stability
from romkit._persistence import _HEADER

RNG = np.random.default_rng(0)


def _step_kernels(n=30, n_out=2, n_in=1):
    t = np.arange(1, n + 1)[:, None, None]
    return (1.0 - np.exp(-t / 5.0)) * np.ones((n, n_out, n_in))


def _signal(n=60, n_in=1):
    return np.sin(np.linspace(0.0, 6.0, n))[:, None] * np.ones((1, n_in))


def _cases():
    X = np.linspace(0.0, 1.0, 12)[:, None]
    y = np.sin(6.0 * X[:, 0])
    Xc = np.linspace(0.0, 1.0, 11)[:, None]
    Xe = np.array([[0.0], [0.4], [0.6], [1.0]])
    f = lambda x: (6 * x - 2) ** 2 * np.sin(12 * x - 4)  # noqa: E731
    fc = lambda x: 0.5 * f(x) + 10 * (x - 0.5) - 5  # noqa: E731
    P = RNG.standard_normal((12, 3)) @ RNG.standard_normal((3, 40))
    Xmf = np.linspace(0.0, 1.0, 10)[:, None]
    Pc = np.sin(np.outer(Xmf[:, 0], np.arange(1, 21)))
    Xme = Xmf[::3]
    Pe = 1.1 * np.sin(np.outer(Xme[:, 0], np.arange(1, 21)))
    Xs = RNG.uniform(-1.0, 1.0, (40, 2))
    labels = (np.hypot(*Xs.T) > 0.6).astype(int)

    U = [np.sin(np.linspace(0, 3 * k, 64))[:, None] for k in (1, 2, 3, 4, 5, 6)]
    srm = dynamics.StepResponseModel(_step_kernels(), dt=0.1)
    Y = [srm.fit().predict(u) for u in U]
    cond = np.linspace(0.0, 1.0, 5)[:, None]
    kernels = np.stack([_step_kernels(20, 1, 1) * (1.0 + c) for c in cond[:, 0]])

    return {
        "Kriging": (lambda: romkit.Kriging().fit(X, y), lambda m: m.predict(X + 0.03)),
        "Kriging-std": (
            lambda: romkit.Kriging(poly=1).fit(X, y),
            lambda m: np.concatenate(m.predict(X + 0.03, return_std=True)),
        ),
        "CoKriging": (
            lambda: romkit.CoKriging(poly_diff=0).fit(Xc, fc(Xc[:, 0]), Xe, f(Xe[:, 0])),
            lambda m: m.predict(Xc + 0.01),
        ),
        "PODBasis": (lambda: romkit.PODBasis(n_components=2).fit(P), lambda m: m.transform(P)),
        "PODSurrogate": (
            lambda: romkit.PODSurrogate(romkit.PODBasis(n_components=3)).fit(X, P),
            lambda m: m.predict(X + 0.02),
        ),
        "MultiFidelityPOD": (
            lambda: romkit.MultiFidelityPOD(
                romkit.PODBasis(n_components=3), romkit.CoKriging(poly_diff=0)
            ).fit(Xmf, Pc, Xme, Pe),
            lambda m: m.predict(Xmf + 0.01),
        ),
        "StepResponseModel": (lambda: srm, lambda m: m.predict(_signal())),
        "TimeVolterra": (
            lambda: dynamics.TimeVolterra(
                _step_kernels(10, 1, 1) * 0.1, np.full((10, 10), 1e-3), dt=0.1
            ).fit(),
            lambda m: m.predict(_signal()),
        ),
        "NonlinearCorrection": (
            lambda: dynamics.NonlinearCorrection(
                dynamics.StepResponseModel(_step_kernels(30, 1, 1), dt=0.1).fit(),
                romkit.Kriging().fit(np.linspace(-1, 1, 7)[:, None], np.linspace(-1, 1, 7) ** 3),
            ).fit(),
            lambda m: m.predict(_signal()),
        ),
        "EffectiveDynamics": (
            lambda: dynamics.EffectiveDynamics(dt=0.1).fit(U, Y),
            lambda m: m.predict(_signal(64)),
        ),
        "KernelSurrogate": (
            lambda: dynamics.KernelSurrogate(dt=0.1).fit(cond, kernels),
            lambda m: m.predict_kernels(cond + 0.1),
        ),
        "SVMBoundary": (
            lambda: stability.SVMBoundary().fit(Xs, labels),
            lambda m: m.decision_function(Xs * 0.9),
        ),
    }


CASES = _cases()


def _assert_same_state(a, b, path="model"):
    """Recursively equal attributes (arrays exactly, nested objects attribute by attribute)."""
    assert type(a) is type(b), path
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, path
        if a.dtype == object:
            for i, (x, y) in enumerate(zip(a.ravel(), b.ravel())):
                _assert_same_state(x, y, f"{path}[{i}]")
        else:
            np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _assert_same_state(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_same_state(x, y, f"{path}[{i}]")
    elif hasattr(a, "__dict__") and not isinstance(a, type):
        _assert_same_state(vars(a), vars(b), path)
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), path
    else:
        assert a == b, path


@pytest.mark.filterwarnings("ignore::romkit.exceptions.IllConditionedWarning")  # start scan
@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
@pytest.mark.parametrize("name", sorted(CASES))
def test_round_trip_every_public_estimator(name, tmp_path):
    build, predict = CASES[name]
    model = build()
    expected = np.asarray(predict(model))
    path = romkit.save(model, tmp_path / f"{name}.romkit")
    loaded = romkit.load(path)
    assert type(loaded) is type(model)
    _assert_same_state(vars(model), vars(loaded))
    np.testing.assert_array_equal(np.asarray(predict(loaded)), expected)
    if hasattr(model, "get_params"):
        p0, p1 = model.get_params(deep=False), loaded.get_params(deep=False)
        assert p0.keys() == p1.keys()


def test_unfitted_estimator_and_params_are_recorded(tmp_path):
    model = romkit.Kriging(poly=1, theta0=[0.5], random_state=3)
    path = romkit.save(model, tmp_path / "k.romkit")
    with zipfile.ZipFile(path) as zf:
        header = json.loads(zf.read(_HEADER))
    assert header["estimator"] == "romkit._kriging:Kriging"
    assert set(header["versions"]) >= {"romkit", "sklearn", "numpy", "scipy", "python"}
    assert header["format_version"] == 1
    params = dict(header["params"]["__dict__"])
    assert params["poly"] == 1 and params["random_state"] == 3
    assert romkit.load(path).get_params() == model.get_params()


def test_no_pickle_in_the_file(tmp_path):
    path = romkit.save(CASES["SVMBoundary"][0](), tmp_path / "svm.romkit")
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        assert _HEADER in names
        for n in names:
            if n.endswith(".npy"):
                # NumPy refuses object arrays without allow_pickle: every array is plain data
                np.lib.format.read_array(zf.open(n), allow_pickle=False)


def test_version_mismatch_warns_or_raises(tmp_path):
    path = romkit.save(CASES["PODBasis"][0](), tmp_path / "pod.romkit")
    _rewrite_header(path, lambda h: h["versions"].update(romkit="0.0.1", sklearn="0.20.0"))
    with pytest.warns(romkit.ModelVersionWarning, match=r"romkit 0\.0\.1 .*scikit-learn 0\.20\.0"):
        romkit.load(path)
    with pytest.raises(ValueError, match="Refit the model"):
        romkit.load(path, strict=True)


def test_newer_format_is_refused(tmp_path):
    path = romkit.save(romkit.PODBasis(), tmp_path / "pod.romkit")
    _rewrite_header(path, lambda h: h.update(format_version=99))
    with pytest.raises(ValueError, match="format 99.*Upgrade romkit"):
        romkit.load(path)


def test_foreign_classes_are_refused_on_load(tmp_path):
    """A crafted file naming os.system (or any non-romkit class) is never imported or run."""
    path = romkit.save(romkit.PODBasis(), tmp_path / "pod.romkit")
    _rewrite_header(path, lambda h: h.update(tree={"__object__": "os:system", "state": []}))
    with pytest.raises(ValueError, match="refusing to load"):
        romkit.load(path)
    _rewrite_header(
        path, lambda h: h.update(tree={"__enum__": "romkit._kriging:Kriging", "value": 1})
    )
    with pytest.raises(ValueError, match="not a class of the expected kind"):
        romkit.load(path)


def test_not_a_model_file(tmp_path):
    bad = tmp_path / "x.romkit"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a romkit model file"):
        romkit.load(bad)
    np.savez(tmp_path / "plain.npz", a=np.ones(3))
    with pytest.raises(ValueError, match="not a romkit model file"):
        romkit.load(tmp_path / "plain.npz")


def test_callables_cannot_be_saved_and_the_message_names_them(tmp_path):
    model = dynamics.NonlinearCorrection(
        dynamics.StepResponseModel(_step_kernels(30, 1, 1), dt=0.1).fit(), lambda u: u**3
    ).fit()
    with pytest.raises(TypeError, match=r"`NonlinearCorrection.steady_model`"):
        romkit.save(model, tmp_path / "ncf.romkit")
    assert not (tmp_path / "ncf.romkit").exists()


def test_plain_data_round_trip(tmp_path):
    data = {
        "a": np.arange(6.0).reshape(2, 3),
        "s": np.array(["x", "yz"]),
        "c": 1 + 2j,
        "nan": float("nan"),
        "inf": -np.inf,
        "t": (1, None, True),
        "set": {1, 2},
        "i": np.int32(7),
        5: "int key",
        "gen": np.random.default_rng(4),
        "ragged": np.array([np.ones(2), np.ones(3)], dtype=object),
    }
    out = romkit.load(romkit.save(data, tmp_path / "d.romkit"))
    assert out["gen"].random() == np.random.default_rng(4).random()
    out.pop("gen"), data.pop("gen")
    assert np.isnan(out.pop("nan")) and np.isnan(data.pop("nan"))
    _assert_same_state(data, out)
    assert type(out["i"]) is np.int32


def _rewrite_header(path, change):
    with zipfile.ZipFile(path) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    header = json.loads(members[_HEADER])
    change(header)
    members[_HEADER] = json.dumps(header).encode()
    with zipfile.ZipFile(path, "w") as zf:
        for n, data in members.items():
            zf.writestr(n, data)
