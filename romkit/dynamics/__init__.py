"""Dynamic models: convolution, nonlinear correction, Volterra, effective dynamics.

Implements Sec. 2.2 (Eq. 2.3-2.19, Fig. 2.2) and Sec. 6.1 (Eq. 6.1) of the FSJI
dissertation. Conventions shared by every model:

* a signal is an array ``(n_steps, n_inputs)`` sampled on a uniform step ``dt``
  (a 1-D array is one input); outputs are ``(n_steps, n_outputs)``;
* several maneuvers are a list of such arrays, or a 3-D array
  ``(n_maneuvers, n_steps, n_channels)``;
* ``predict(u)`` returns ``(n_steps, n_outputs)`` for one signal and a list
  (or a 3-D array) for a list (a 3-D array);
* ``dt`` may be a float or a time vector, which must be uniformly spaced;
* kernels are exposed as attributes (``step_responses_``, ``impulse_responses_``,
  ``kernel1_``, ``kernel2_``, ``kernel1_freq_``, ``kernel2_freq_``).

Discrete-time kernels are *per sample*: an impulse kernel ``h[n]`` is the
response to a one-sample pulse of unit height at ``n = 0`` (a continuous
impulse response times ``dt``); a step kernel ``H[n]`` is the response to a unit
step applied from sample 0, so ``h[n] = H[n] - H[n-1]``.

Classes
-------
StepResponseModel(step_responses, dt=1.0, y0=None, input_ref=None, kind="step",
                  method="fft")
    Duhamel superposition, Eq. 2.3 / Eq. 6.1. ``step_responses`` is
    ``(n_kernel, n_outputs, n_inputs)``; a step kernel is held at its last value
    beyond ``n_kernel``, an impulse kernel is zero there. ``y0`` is the steady
    term (``(n_outputs,)``) or a baseline trajectory ``(n, n_outputs)``;
    ``input_ref`` is ``None`` (zero), an ``(n_inputs,)`` reference, or
    ``"initial"`` (each signal's own ``u[0]``, as in Eq. 6.1). Built from
    kernels (no data fit needed) or by
    ``StepResponseModel.from_simulator(simulate, u_ref, step_sizes, n_steps,
    dt, kind="step")``
    with ``simulate(u (n_steps, n_inputs)) -> y (n_steps, n_outputs)``.
    ``steady_state(u)`` gives the linear DC response ``y0 + G (u - input_ref)``.
NonlinearCorrection(linear_model, steady_model, delta=None)
    Eq. 2.4-2.6: ``y_hat = f_c * y_linear``,
    ``f_c = (y_ss_nonlinear + d) / (y_ss_linear + d)`` with ``d = delta *
    sign(y_ss_linear)`` (so the denominator never falls below ``delta``);
    ``delta=None`` uses 1e-2 times the largest ``|y_ss_linear|`` of the signal.
    ``steady_model`` is a fitted regressor with ``predict`` or a callable
    ``u (n_steps, n_inputs) -> y_ss (n_steps, n_outputs)``. Call ``fit()``
    (no data needed) then ``predict(u)``.
TimeVolterra(kernel1, kernel2=None, dt=1.0, y0=None, input_ref=None)
    Eq. 2.7 in discrete form; ``kernel1`` ``(M, n_outputs, n_inputs)``,
    ``kernel2`` ``(M, M, n_outputs, n_inputs, n_inputs)`` (or ``(M, M)`` SISO).
    ``TimeVolterra.from_simulator(simulate, n_steps, dt, amplitude=1.0,
    memory=None, u_ref=None)``
    identifies the kernels from impulse, doubled-impulse and lagged-impulse
    responses (Eq. 2.8), including cross kernels for several inputs.
EffectiveDynamics(order=1, kernel="impulse", ridge=0.0, steady_model=None, n_freq=None,
                  band_hz=None, memory=None, tail="fit", input_ref=None, dt=1.0, n_iter=50,
                  warmup=0, causal=True, offset="fit")
    Eq. 2.10-2.19: first (ED) and second order (EDV) kernels identified by
    least squares frequency bin by frequency bin from many maneuvers of equal
    length, with the zero padding of Fig. 2.2 (``tail="mirror"``; ``"zero"``
    is exact for records ending at rest; ``"fit"`` imputes the unobserved
    ringdown and, with ``warmup``, the start of segments cut from a long
    record: the default); ``steady_model`` gives the EDC / EDVC
    zero-frequency correction. ``fit(U, Y)``, ``predict(u)`` (causal part of
    the kernels by default; ``causal=False``: the two-sided identified kernels,
    equal to the padded-grid product on records of the training length),
    ``predict_frequency(u)`` (the padded-grid product, training length only).
    The dissertation's processing is ``tail="mirror", causal=False,
    offset=None``.
RegularizedVolterra(order=1, memory=100, memory2=None, prior="tc", dt=1.0, holdout=0.2)
    First- and second-order kernels from records of any length by
    regularized least squares with stable-spline (TC / DC) priors whose
    hyperparameters maximize the marginal likelihood (Pillonetto, Chen &
    Ljung; second order after Birpoutsoukis et al. 2017);
    ``predict(u, return_std=True)`` adds the posterior predictive std; an
    ``OrderWarning`` when order 2 does not beat order 1 on a held-out part of
    the training records; ``StepResponseModel.from_data`` uses it for step
    responses.
Hammerstein(degree=3, memory=100), Wiener(degree=3, memory=100)
    Block-structured models (a static polynomial before or after an FIR
    filter), identified from free per-power filters / the best linear
    approximation and refined jointly by Gauss-Newton.
WienerHammerstein(degree=3, memory=50)
    FIR - static polynomial - FIR (``memory`` one integer or the pair of
    lags), from a Wiener and a Hammerstein start refined jointly
    (Levenberg-Marquardt); ``volterra_kernels()`` gives its ``h1, h2``.
SignalModel, segment_record(u, y, length, hop, warmup)
    The shared base (an abstract class: a model implements ``fit`` and
    ``_predict_one``; it inherits ``predict(u, u_past=None)``, ``score`` R^2 and
    ``rmse``) and the helper that cuts a long record into maneuvers.
check_pairs(U, Y), lti_response(h, x, method="fft"), resolve_dt(dt)
    The pieces a new model needs: validated (input, output) maneuver pairs,
    the causal MIMO convolution of Eq. 2.3, and ``dt`` from a float or a
    uniform time vector.
KernelSurrogate(regressor=None, kind="step", dt=1.0)
    Kriging (``romkit.Kriging`` by default) of kernels over condition
    parameters; ``fit(conditions (n, d), kernels (n, n_kernel, n_outputs, n_inputs))``,
    ``predict_kernels(conditions)``, ``model_at(condition)`` (a
    StepResponseModel), ``predict_trajectory(u, conditions, y0=None)``
    (Eq. 6.1 with condition-dependent kernels) and ``loo()``.
"""

from romkit.exceptions import DivergenceWarning, SimulationDivergedError

from ._base import Segments, SignalModel, segment_record
from ._blocks import Hammerstein, Wiener, WienerHammerstein
from ._convolution import NonlinearCorrection, StepResponseModel
from ._effective import EffectiveDynamics, IdentifiabilityWarning
from ._narx import NARX
from ._regularized import OrderWarning, RegularizedVolterra, prior_covariance
from ._signals import check_pairs, lti_response, resolve_dt
from ._surrogate import KernelLOOResult, KernelSurrogate
from ._volterra import TimeVolterra

__all__ = [
    "DivergenceWarning",
    "EffectiveDynamics",
    "Hammerstein",
    "IdentifiabilityWarning",
    "KernelLOOResult",
    "KernelSurrogate",
    "NARX",
    "NonlinearCorrection",
    "OrderWarning",
    "RegularizedVolterra",
    "Segments",
    "SignalModel",
    "SimulationDivergedError",
    "StepResponseModel",
    "TimeVolterra",
    "check_pairs",
    "lti_response",
    "Wiener",
    "WienerHammerstein",
    "prior_covariance",
    "resolve_dt",
    "segment_record",
]
