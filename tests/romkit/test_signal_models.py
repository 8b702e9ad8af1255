"""The estimator checks every dynamic model (every SignalModel subclass) passes.

clone, get_params / set_params, fit returning self, save / load, one signal, a
list of signals and a 3-D array, a 1-D signal for one input, ``u_past``,
predict before fit, and score / rmse. A model added to ``romkit.dynamics`` is
picked up automatically (built with its defaults and fitted on the data below);
give it an entry in ``BUILD`` if it needs constructor arguments.
"""

import inspect
import warnings

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

import romkit
import romkit.dynamics as dyn
from romkit import Kriging
from romkit.dynamics import SignalModel

RNG = np.random.default_rng(11)
H = np.cumsum(0.4 * 0.75 ** np.arange(10))[:, None, None]
TRUE = dyn.StepResponseModel(H).fit()
U = [RNG.standard_normal((48, 1)) for _ in range(12)]
Y = [TRUE.predict(u) + 0.05 * u**2 for u in U]
_STEADY = Kriging().fit(np.linspace(-3, 3, 9)[:, None], 1.2 * H[-1, 0, 0] * np.linspace(-3, 3, 9))

#: model class -> (unfitted model, fit arguments); other subclasses: cls() fitted on (U, Y)
BUILD = {
    dyn.StepResponseModel: (lambda: dyn.StepResponseModel(H), ()),
    dyn.TimeVolterra: (lambda: dyn.TimeVolterra(np.diff(H, axis=0, prepend=0.0)), ()),
    dyn.NonlinearCorrection: (lambda: dyn.NonlinearCorrection(TRUE, _STEADY), ()),
    dyn.EffectiveDynamics: (lambda: dyn.EffectiveDynamics(order=1), (U, Y)),
    dyn.RegularizedVolterra: (lambda: dyn.RegularizedVolterra(memory=10), (U, Y)),
    dyn.Hammerstein: (lambda: dyn.Hammerstein(degree=2, memory=10), (U, Y)),
    dyn.Wiener: (lambda: dyn.Wiener(degree=2, memory=10), (U, Y)),
    dyn.WienerHammerstein: (lambda: dyn.WienerHammerstein(degree=2, memory=(6, 4)), (U, Y)),
}


#: models whose clone cannot be refitted, with the reason
NO_REFIT_AFTER_CLONE = {
    dyn.NonlinearCorrection: (
        "it combines already fitted models (fit takes no data); clone, as scikit-learn's, "
        "returns unfitted copies of them"
    ),
}


def _subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


MODELS = sorted(
    {c for c in _subclasses(SignalModel) if not inspect.isabstract(c)}
    & {getattr(dyn, n) for n in dyn.__all__ if inspect.isclass(getattr(dyn, n))},
    key=lambda c: c.__name__,
)


def _build(cls):
    make, args = BUILD.get(cls, (cls, (U, Y)))
    return make(), args


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_every_public_dynamic_model_is_checked():
    assert set(BUILD) <= set(MODELS)
    assert {m.__name__ for m in MODELS} >= {
        "EffectiveDynamics",
        "NonlinearCorrection",
        "RegularizedVolterra",
        "StepResponseModel",
        "TimeVolterra",
    }


@pytest.mark.parametrize("cls", MODELS, ids=lambda c: c.__name__)
def test_signal_model_contract(cls, tmp_path):
    model, args = _build(cls)
    # predict before fit
    with pytest.raises(NotFittedError):
        model.predict(U[0])
    # clone and parameters
    params = model.get_params(deep=False)
    twin = clone(model)
    assert type(twin) is cls and set(twin.get_params(deep=False)) == set(params)
    assert twin.set_params(**params) is twin
    # fit returns self
    assert model.fit(*args) is model
    n_out = model.n_outputs_
    # one signal, a list, a 3-D array, a 1-D signal
    one = model.predict(U[0])
    assert one.shape == (48, n_out) and np.all(np.isfinite(one))
    several = model.predict(U[:3])
    assert isinstance(several, list) and len(several) == 3
    for u, p in zip(U[:3], several):
        np.testing.assert_array_equal(p, model.predict(u))
    stacked = model.predict(np.stack(U[:3]))
    assert stacked.shape == (3, 48, n_out)
    np.testing.assert_array_equal(stacked[1], several[1])
    np.testing.assert_array_equal(model.predict(U[0][:, 0]), one)
    # u_past: the model is run over [u_past, u] and the first samples are dropped
    past, rest = U[1][:20], U[1][20:]
    np.testing.assert_allclose(
        model.predict(rest, u_past=past), model.predict(U[1])[20:], rtol=1e-12, atol=1e-12
    )
    # a refit of the clone gives the same predictions
    if cls not in NO_REFIT_AFTER_CLONE:
        again = clone(model).fit(*args)
        np.testing.assert_allclose(again.predict(U[0]), one, rtol=1e-12, atol=1e-12)
    # score and rmse
    assert np.isfinite(model.score(U[:4], Y[:4])) and model.rmse(U[:4], Y[:4]) >= 0
    # save / load round trip, bit-identical predictions
    path = tmp_path / "model.romkit"
    romkit.save(model, path)
    loaded = romkit.load(path)
    assert type(loaded) is cls
    np.testing.assert_array_equal(loaded.predict(U[0]), one)
