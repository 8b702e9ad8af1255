"""A loads reduced-order model built from any steady and unsteady loads solver (Sec. 6.1).

The dissertation's FSJI ROM (Sec. 6.1-6.2) has two parts, both assembled here
from romkit pieces so that a user can build one from their own solver:

* a **steady model** (:class:`SteadyLoadsROM`): POD of the surface-pressure
  snapshots plus Kriging of the modal amplitudes over the 9 model inputs
  (:class:`romkit.PODSurrogate`), the forces, moments and generalized forces
  either integrated from the predicted field (linear functionals) or modelled
  directly by a Kriging of the load coefficients;
* a **linear unsteady model**: step responses (Eq. 6.1) identified at sampled
  flight conditions and Kriged over them (:class:`romkit.dynamics.KernelSurrogate`),
  corrected toward the steady model by the nonlinear correction factor
  (Eq. 2.4-2.6, :class:`romkit.dynamics.NonlinearCorrection`), assembled by
  :func:`ncf_model`.

:class:`PerOutputKriging` is the second multi-output strategy the steady model
chooses between by leave-one-out: one Kriging (own theta) per output column
instead of one shared theta for all of them (romkit's
:class:`romkit.ColumnGroupRegressor` with ``Kriging(poly=1)``).
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils.validation import check_is_fitted, validate_data

from romkit import ColumnGroupRegressor, Kriging
from romkit.dynamics import NonlinearCorrection
from romkit.utils import check_array, check_estimator

__all__ = ["PerOutputKriging", "SteadyLoadsROM", "VaryingOutputs", "ncf_model", "step_responses"]


def _default_kriging():
    return Kriging(poly=1)


class PerOutputKriging(ColumnGroupRegressor):
    """One regressor per output column (own hyperparameters), with closed-form LOO.

    :class:`romkit.ColumnGroupRegressor` with ``groups="separate"`` and
    ``romkit.Kriging(poly=1)`` as the default regressor: ``romkit.Kriging``
    fitted on several outputs shares one correlation model (one theta)
    between them; here each output gets its own. The closed-form
    leave-one-out of each column's regressor (``loo_predict``) is stacked, so
    :func:`romkit.validation.leave_one_out` and :class:`romkit.PODSurrogate`
    keep their closed form.

    Parameters
    ----------
    estimator : regressor, optional
        Unfitted single-output regressor, cloned per column. Default
        ``romkit.Kriging(poly=1)``.

    Attributes
    ----------
    estimators_ : list of fitted regressors
        One per output column.
    groups_ : list of numpy.ndarray
        ``[0], [1], ...``: one column per regressor.
    n_outputs_ : int
    """

    def __init__(self, estimator=None):
        self.estimator = estimator

    def _base(self):
        if self.estimator is None:
            return _default_kriging()
        return check_estimator(
            self.estimator, "estimator", owner="PerOutputKriging", methods=("fit", "predict")
        )

    def _groups(self, Y):
        return [np.array([j]) for j in range(Y.shape[1])]


class VaryingOutputs(RegressorMixin, BaseEstimator):
    """Regress only the output columns that vary; predict the constant ones as constants.

    ``romkit.Kriging`` refuses a constant output column (zero process
    variance). Kernels of many loads contain such columns (a load that does not
    respond to an input, e.g. the side force to a pitch step of a body of
    revolution, or the first lag of a causal response), so this wrapper fits
    ``regressor`` on the varying columns only.

    Parameters
    ----------
    regressor : regressor, optional
        Unfitted multi-output regressor (default ``romkit.Kriging(poly=1)``).
    rtol : float, default 1e-12
        A column is constant when its peak-to-peak range is at most ``rtol``
        times the largest absolute value in ``y`` (or exactly constant).

    Attributes
    ----------
    regressor_ : fitted regressor or None
        None when every column is constant.
    varying_ : ndarray of bool, shape (n_outputs,)
    constant_ : ndarray, shape (n_outputs,)
        Column means (the prediction of the constant columns).
    """

    def __init__(self, regressor=None, rtol=1e-12):
        self.regressor = regressor
        self.rtol = rtol

    def fit(self, X, y):
        """Fit ``regressor`` on the varying columns of ``y`` (n_samples, n_outputs)."""
        named = X
        X = check_array(X, "X", ndim=2, min_rows=2)
        # n_features_in_ and feature_names_in_ (a DataFrame's columns), as scikit-learn
        validate_data(self, named if hasattr(named, "columns") else X, skip_check_array=True)
        Y = check_array(y, "y", ndim=2, min_rows=2)
        self.constant_ = Y.mean(axis=0)
        ptp = np.ptp(Y, axis=0)
        self.varying_ = ptp > self.rtol * max(float(np.abs(Y).max()), 0.0)
        base = _default_kriging() if self.regressor is None else self.regressor
        self.regressor_ = clone(base).fit(X, Y[:, self.varying_]) if self.varying_.any() else None
        return self

    def _fill(self, n, part):
        out = np.tile(self.constant_, (n, 1))
        if part is not None:
            out[:, self.varying_] = np.asarray(part, dtype=float).reshape(n, -1)
        return out

    def predict(self, X):
        """Predictions, shape (n, n_outputs)."""
        check_is_fitted(self)
        if hasattr(X, "columns"):
            validate_data(self, X, reset=False, skip_check_array=True)
        X = check_array(X, "X", ndim=2)
        part = None if self.regressor_ is None else self.regressor_.predict(X)
        return self._fill(X.shape[0], part)

    def loo_predict(self):
        """Closed-form leave-one-out predictions (constant columns are exact)."""
        check_is_fitted(self)
        if self.regressor_ is None:
            raise ValueError("Every output column is constant: there is nothing to cross-validate.")
        part = self.regressor_.loo_predict()
        return self._fill(part.shape[0], part)


class SteadyLoadsROM(BaseEstimator):
    """Steady loads model: a POD + Kriging field surrogate and direct models of the loads.

    Parameters
    ----------
    field_model : romkit.PODSurrogate
        Unfitted field surrogate of the surface pressure (cloned in ``fit``);
        its ``functionals`` turn a field into the loads.
    load_models : dict of str to regressor, optional
        Unfitted regressors of the loads themselves, by name.
    choice : sequence of str, optional
        Per load, ``"integrated"`` (from the predicted field) or a key of
        ``load_models``. Default: all integrated.
    field_transform : (forward, inverse), optional
        Model ``g = forward(X, fields)`` instead of the fields and map the
        predictions back with ``inverse(X, g)`` (picklable functions; e.g. a
        log of the pressure). The loads are then integrated from the
        back-transformed field.

    Attributes
    ----------
    field_model_ : fitted PODSurrogate
    load_models_ : dict of fitted regressors (only those named in ``choice``)
    choice_ : tuple of str
    n_loads_ : int
    mode_loads_ : ndarray of shape (n_components, n_loads)
        Loads of each POD mode (unit scaled amplitude).
    mean_loads_ : ndarray of shape (n_loads,)
        Loads of the basis mean field.
    """

    def __init__(self, field_model, load_models=None, choice=None, field_transform=None):
        self.field_model = field_model
        self.load_models = load_models
        self.choice = choice
        self.field_transform = field_transform

    def fit(self, X, fields, loads=None, fitted_field=None):
        """Fit the field surrogate, and the direct load models on ``loads``.

        Parameters
        ----------
        X : array_like of shape (n_samples, n_inputs)
        fields : array_like of shape (n_samples, n_points)
        loads : array_like of shape (n_samples, n_loads), optional
            Needed when ``choice`` names a direct model.
        fitted_field : fitted PODSurrogate, optional
            ``field_model`` already fitted on ``(X, fields)`` (e.g. during model
            selection); used as is instead of a refit (its ``functionals`` are
            replaced by ``field_model``'s).

        Returns
        -------
        self
        """
        X = check_array(X, "X", ndim=2, min_rows=2)
        if self.field_model.functionals is None:
            raise ValueError("`field_model` must have `functionals` (one row per load).")
        n_loads = np.atleast_2d(self.field_model.functionals).shape[0]
        choice = ("integrated",) * n_loads if self.choice is None else tuple(self.choice)
        models = dict(self.load_models or {})
        bad = [c for c in choice if c != "integrated" and c not in models]
        if len(choice) != n_loads or bad:
            raise ValueError(
                f"`choice` must give one of 'integrated' or {sorted(models)} per load "
                f"({n_loads}); got {self.choice!r}."
            )
        fields = check_array(fields, "fields", ndim=2)
        target = fields if self.field_transform is None else self.field_transform[0](X, fields)
        if fitted_field is None:
            self.field_model_ = clone(self.field_model).fit(X, target)
        else:
            check_is_fitted(fitted_field)
            if fitted_field.n_points_ != np.shape(fields)[1]:
                raise ValueError(
                    f"`fitted_field` was fitted on {fitted_field.n_points_} points; "
                    f"`fields` has {np.shape(fields)[1]}."
                )
            self.field_model_ = fitted_field
            self.field_model_.functionals = self.field_model.functionals
        self.load_models_ = {}
        used = sorted(set(choice) - {"integrated"})
        if used:
            if loads is None:
                raise ValueError("`loads` must be given to fit the direct load models.")
            Q = check_array(loads, "loads", ndim=2)
            if Q.shape != (X.shape[0], n_loads):
                raise ValueError(
                    f"`loads` must have shape ({X.shape[0]}, {n_loads}); got {Q.shape}."
                )
            # each model is fitted on all loads (as it was cross-validated) and
            # supplies the loads that chose it
            for name in used:
                cols = [j for j, c in enumerate(choice) if c == name]
                self.load_models_[name] = (cols, clone(models[name]).fit(X, Q))
        self.choice_ = choice
        self.n_loads_ = n_loads
        # loads of a field are linear in its modal amplitudes: q = mean @ L^T + a @ (U^T L^T)
        basis = self.field_model_.basis_
        L = np.atleast_2d(np.asarray(self.field_model.functionals, dtype=float))
        self.mode_loads_ = basis.components_ @ L.T
        self.mean_loads_ = basis.mean_ @ L.T
        return self

    def predict_fields(self, X):
        """Predicted surface-pressure fields, shape (n, n_points)."""
        check_is_fitted(self)
        g = self.field_model_.predict(X)
        return g if self.field_transform is None else self.field_transform[1](X, g)

    def predict_loads(self, X):
        """Predicted loads, shape (n, n_loads): integrated or direct per ``choice``."""
        check_is_fitted(self)
        # the integrated loads from the amplitudes (no field is formed): equal to
        # field_model_.predict_integrated(X), at a cost independent of the panel count
        if self.field_transform is None:
            out = self.mean_loads_ + self.field_model_.predict_amplitudes(X) @ self.mode_loads_
        else:  # a nonlinear transform: integrate the back-transformed field
            out = self.predict_fields(X) @ np.atleast_2d(self.field_model.functionals).T
        for cols, model in self.load_models_.values():
            out[:, cols] = np.asarray(model.predict(X), dtype=float).reshape(out.shape)[:, cols]
        return out


def ncf_model(kernel_surrogate, condition, steady, y0, input_ref, delta=None):
    """Build the unsteady NCF model at one flight condition (Sec. 6.2.3, Eq. 6.1 + Eq. 2.4-2.6).

    Parameters
    ----------
    kernel_surrogate : romkit.dynamics.KernelSurrogate
        Fitted surrogate of the step responses over flight conditions.
    condition : array_like of shape (n_parameters,)
        Flight condition at which the step responses are predicted.
    steady : callable
        ``u (n_steps, n_inputs) -> y_ss (n_steps, n_outputs)``: the steady
        (nonlinear) model evaluated along the input history.
    y0 : array_like of shape (n_outputs,)
        Steady loads at the reference input.
    input_ref : array_like of shape (n_inputs,)
        Reference input about which the step responses were identified.
    delta : float, optional
        Denominator floor of the correction factor (see
        :class:`romkit.dynamics.NonlinearCorrection`).

    Returns
    -------
    tuple of (StepResponseModel, NonlinearCorrection)
        The linear convolution model (Eq. 6.1) and the corrected one.
    """
    linear = kernel_surrogate.model_at(condition, y0=y0, input_ref=input_ref)
    return linear, NonlinearCorrection(linear, steady, delta=delta).fit()


def step_responses(simulate, u_ref, step_sizes, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Identify the unit step responses of ``simulate`` about ``u_ref`` (Eq. 6.1 kernels ``H_i^j``).

    The step is applied at sample 1 of a record that starts at the reference
    (sample 0), so a simulator that starts from the steady state of its first
    input still sees the transient; the kernel is the change from the
    reference run, divided by the step size, from sample 1 on.

    Returns
    -------
    H : ndarray of shape (n_steps, n_outputs, n_inputs)
    y_ref : ndarray of shape (n_steps, n_outputs)
        The reference run (samples 1 ... n_steps).
    """
    u_ref = np.asarray(u_ref, dtype=float)
    base = np.tile(u_ref, (n_steps + 1, 1))
    y_ref = np.asarray(simulate(base), dtype=float)
    H = np.empty((n_steps, y_ref.shape[1], u_ref.size))
    for i, s in enumerate(step_sizes):
        u = base.copy()
        u[1:, i] += s
        H[:, :, i] = (np.asarray(simulate(u), dtype=float)[1:] - y_ref[1:]) / s
    return H, y_ref[1:]
