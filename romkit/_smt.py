"""Any SMT surrogate as a scikit-learn regressor (optional extra ``romkit[smt]``).

SMT (Bouhlel et al. 2019, the Surrogate Modeling Toolbox) is imported lazily, in
``fit``: ``import romkit`` never needs it.
"""

from __future__ import annotations

import contextlib
import copy
import io

import numpy as np
from sklearn.base import BaseEstimator, MultiOutputMixin, RegressorMixin

from romkit._multioutput import validate_fit_data, validate_predict_data

__all__ = ["SMTRegressor"]


def _import_smt_models():
    """``(smt.surrogate_models, SurrogateModel base class)``, imported on first use."""
    try:
        import smt.surrogate_models as sm
        from smt.surrogate_models.surrogate_model import SurrogateModel
    except ImportError as exc:  # pragma: no cover - exercised only without smt
        raise ImportError(
            "SMTRegressor needs the SMT package: install the optional extra "
            "`pip install fsji-romkit[smt]` (or `pip install smt`)."
        ) from exc
    return sm, SurrogateModel


class SMTRegressor(MultiOutputMixin, RegressorMixin, BaseEstimator):
    """An SMT surrogate model (KRG, KPLS, KPLSK, RBF, IDW, LS, QP, ...) as a regressor.

    It follows scikit-learn's estimator contract, so it can be the regressor of
    :class:`romkit.PODSurrogate`, be validated with
    :func:`romkit.validation.leave_one_out` (by refitting: SMT has no
    closed-form LOO) and feed the bootstrap confidence intervals, and sit in
    the benchmark tables beside romkit's own models.

    Parameters
    ----------
    model : str or SMT surrogate, default "KRG"
        Name of a class in ``smt.surrogate_models`` or an unfitted SMT
        surrogate instance (deep-copied in ``fit``, so the given instance is
        never trained).
    options : dict, optional
        Keyword options of the SMT constructor (only with a class name), e.g.
        ``{"poly": "quadratic", "corr": "squar_exp"}``. ``print_global`` is
        False unless given.

    Attributes
    ----------
    model_ : SMT surrogate
        The trained SMT model.
    n_features_in_ : int
    n_outputs_ : int

    Notes
    -----
    SMT's Kriging models share one set of hyperparameters across the columns
    of a multi-output ``y`` (and warn about it); with :class:`romkit.PODSurrogate`
    the default ``separate_modes="auto"`` fits the dominant modes one by one.
    SMT's own console output during training is suppressed.
    """

    def __init__(self, model="KRG", options=None):
        self.model = model
        self.options = options

    def _build(self):
        sm, base = _import_smt_models()
        if isinstance(self.model, str):
            cls = getattr(sm, self.model, None)
            if not (isinstance(cls, type) and issubclass(cls, base)):
                names = sorted(
                    n
                    for n in dir(sm)
                    if isinstance(getattr(sm, n), type) and issubclass(getattr(sm, n), base)
                )
                raise ValueError(
                    "The 'model' parameter of SMTRegressor must name a surrogate class of "
                    f"smt.surrogate_models (one of {names}) or be an SMT surrogate instance. "
                    f"Got {self.model!r} instead."
                )
            if self.options is not None and not (
                isinstance(self.options, dict) and all(isinstance(k, str) for k in self.options)
            ):
                raise ValueError(
                    "The 'options' parameter of SMTRegressor must be None or a dict of SMT "
                    f"option names to values. Got {self.options!r} instead."
                )
            opts = {"print_global": False, **(self.options or {})}
            try:
                return cls(**opts)
            except (AssertionError, TypeError, ValueError, KeyError) as exc:
                try:
                    declared = f" Options it declares: {sorted(cls().options._dict)}."
                except Exception:  # noqa: BLE001 - the list is a hint only
                    declared = ""
                raise ValueError(
                    f"The 'options' parameter of SMTRegressor is not valid for SMT's "
                    f"{self.model}: {exc}.{declared}"
                ) from None
        if isinstance(self.model, base):
            if self.options:
                raise ValueError(
                    "The 'options' parameter of SMTRegressor must be None when 'model' is an "
                    f"SMT instance (set them on the instance). Got {self.options!r} instead."
                )
            return copy.deepcopy(self.model)
        raise ValueError(
            "The 'model' parameter of SMTRegressor must be a class name of "
            "smt.surrogate_models or an SMT surrogate instance. "
            f"Got {type(self.model).__name__} instead."
        )

    def fit(self, X, y):
        """Train the SMT model on ``(X, y)``.

        Parameters
        ----------
        X : array_like of shape (n_samples, n_features)
        y : array_like of shape (n_samples,) or (n_samples, n_outputs)

        Returns
        -------
        self
        """
        X, Y = validate_fit_data(self, X, y)
        model = self._build()
        model.set_training_values(X, Y)
        with contextlib.redirect_stdout(io.StringIO()):
            model.train()
        self.model_ = model
        self.n_outputs_ = Y.shape[1]
        return self

    def predict(self, X, return_std=False):
        """SMT's ``predict_values`` (and ``sqrt(predict_variances)`` with ``return_std``).

        Parameters
        ----------
        X : array_like of shape (n, n_features)
        return_std : bool, default False
            Only for SMT models that support variances (Kriging family).

        Returns
        -------
        mean : ndarray of shape (n,) or (n, n_outputs)
        std : ndarray, same shape, only when ``return_std`` is True
        """
        X, return_std = validate_predict_data(self, X, return_std, owner="SMTRegressor.predict")
        mean = np.asarray(self.model_.predict_values(X), dtype=float)
        if self._single:
            mean = mean[:, 0]
        if not return_std:
            return mean
        if not self.model_.supports.get("variances", False):
            raise ValueError(
                f"return_std=True needs an SMT model with variances; "
                f"{type(self.model_).__name__} has none."
            )
        std = np.sqrt(np.maximum(np.asarray(self.model_.predict_variances(X), dtype=float), 0))
        return mean, (std[:, 0] if self._single else std)
