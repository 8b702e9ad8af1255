"""The nonlinear mass-spring-damper benchmark of dissertation Sec. 6.3.

The system (Table 6.10, Eq. 6.2-6.3) is

    m eta'' + c(eta) eta' + k(eta) eta = F,   k(eta) = k0 + k2 eta^2,
    c(eta) = beta k(eta),

with f = 5 Hz, m = 1, k0 = (2 pi f)^2, k2 = k0^3 / 8 and beta = 0.01 (stiffness
proportional, hence state dependent, damping). With x = k0 eta the static
equation reads x + (k2 / k0^3) x^3 = F, i.e. x + x^3 / 8 = F for the Table 6.10
values: the force F is already the dimensionless measure of nonlinearity.

This module holds the system (:class:`MSDSystem`), its steady-state curve and
range of linearity, its unit responses, the random force signals of Eq. 6.4
(:func:`force_signals`) and the one place where the study's reading of the
dissertation's partly implicit signal parameters is fixed and justified
(:class:`MSDStudyConfig`). The study itself is :mod:`fsji_cases.studies.msd`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from romkit.utils import Interval, check_array, check_positive, check_random_state, check_scalar
from romkit.validation import mae_peak_to_peak

__all__ = [
    "MSDStudyConfig",
    "MSDSystem",
    "force_signals",
    "record_mae_peak_to_peak",
]

_METHODS = ("euler", "rk4")


@dataclass(frozen=True)
class MSDSystem:
    """Nonlinear mass-spring-damper of Table 6.10 (Eq. 6.2-6.3).

    Parameters
    ----------
    frequency : float, default 5.0
        Linear natural frequency f in Hz; sets ``k0 = (2 pi f)^2 m`` when ``k0``
        is not given and the default time step ``1 / (200 f)``.
    mass : float, default 1.0
        Generalized mass m (> 0).
    k0 : float, optional
        Linear stiffness (> 0). Default ``(2 pi f)^2`` (Table 6.10, m = 1).
    k2 : float, optional
        Cubic stiffness coefficient of ``k(eta) = k0 + k2 eta^2`` (>= 0).
        Default ``k0^3 / 8`` (Table 6.10). ``k2 = 0`` gives a linear oscillator.
    beta : float, default 0.01
        Stiffness-proportional damping factor: ``c(eta) = beta k(eta)`` (>= 0).

    Raises
    ------
    ValueError
        If a parameter breaks its rule (e.g. ``mass <= 0``).

    Examples
    --------
    >>> sys = MSDSystem()
    >>> round(sys.linearity_limit(), 3)
    1.048
    """

    frequency: float = 5.0
    mass: float = 1.0
    k0: float | None = None
    k2: float | None = None
    beta: float = 0.01

    def __post_init__(self):
        f = check_positive(self.frequency, "frequency")
        m = check_positive(self.mass, "mass")
        k0 = (2.0 * math.pi * f) ** 2 * m if self.k0 is None else check_positive(self.k0, "k0")
        k2 = k0**3 / 8.0 if self.k2 is None else check_positive(self.k2, "k2", strict=False)
        beta = check_positive(self.beta, "beta", strict=False)
        for name, value in (("frequency", f), ("mass", m), ("k0", k0), ("k2", k2), ("beta", beta)):
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ basics
    @property
    def dt(self) -> float:
        """Default time step of the dissertation, ``1 / (200 f)`` (1 ms at 5 Hz)."""
        return 1.0 / (200.0 * self.frequency)

    @property
    def omega0(self) -> float:
        """Linear natural circular frequency ``sqrt(k0 / m)`` in rad/s."""
        return math.sqrt(self.k0 / self.mass)

    @property
    def damping_ratio0(self) -> float:
        """Linear damping ratio ``beta k0 / (2 sqrt(k0 m))`` (0.157 for Table 6.10)."""
        return self.beta * self.k0 / (2.0 * math.sqrt(self.k0 * self.mass))

    def stiffness(self, eta):
        """State-dependent stiffness ``k(eta) = k0 + k2 eta^2`` (Eq. 6.3)."""
        eta = np.asarray(eta, dtype=float)
        return self.k0 + self.k2 * eta * eta

    def damping(self, eta):
        """State-dependent damping ``c(eta) = beta k(eta)`` (Table 6.10)."""
        return self.beta * self.stiffness(eta)

    # ------------------------------------------------------------ steady state
    def steady_state(self, force):
        """Return the static displacement, the real root of ``k0 eta + k2 eta^3 = F`` (Eq. 6.2-6.3).

        Uses the hyperbolic form of the single real root of a depressed cubic,
        ``eta = 2 sqrt(p/3) sinh(asinh(3 q / (2 p) sqrt(3 / p)) / 3)`` with
        ``p = k0 / k2`` and ``q = F / k2``, which has no cancellation for small F.

        Parameters
        ----------
        force : array_like
            Static force(s) F.

        Returns
        -------
        numpy.ndarray
            Displacement(s), same shape as ``force``.
        """
        force = check_array(force, "force")
        if self.k2 == 0.0:
            return force / self.k0
        p = self.k0 / self.k2
        q = force / self.k2
        s = 2.0 * np.sqrt(p / 3.0)
        return s * np.sinh(np.arcsinh(1.5 * q / p * np.sqrt(3.0 / p)) / 3.0)

    def linear_steady_state(self, force):
        """Return the static displacement of the linearized spring, ``F / k0``."""
        return check_array(force, "force") / self.k0

    def linearity_limit(self, tol: float = 0.1) -> float:
        """Largest static force whose nonlinear response is within ``tol`` of the linear one.

        The range of linearity of Sec. 6.3.1 (Fig. 6.14, "10 % rule"): the
        nonlinear steady state differs from ``F / k0`` by ``tol`` relative when
        ``eta = (1 - tol) F / k0`` solves ``k0 eta + k2 eta^3 = F``, i.e.
        ``F = sqrt(tol k0^3 / (k2 (1 - tol)^3))`` (1.048 for Table 6.10; the
        dissertation reads "inputs greater than 1 lead to nonlinear response").

        Parameters
        ----------
        tol : float, default 0.1
            Relative difference, in (0, 1).

        Returns
        -------
        float
            The limit force (``inf`` for a linear spring, ``k2 = 0``).
        """
        tol = check_positive(tol, "tol")
        if tol >= 1.0:
            raise ValueError(f"`tol` must be in (0, 1); got {tol!r}.")
        if self.k2 == 0.0:
            return math.inf
        return math.sqrt(tol * self.k0**3 / (self.k2 * (1.0 - tol) ** 3))

    # -------------------------------------------------------------- dynamics
    def simulate(self, force, dt: float | None = None, *, method: str = "euler", eta0=0.0, v0=0.0):
        """Integrate Eq. 6.2 for one or many force histories at once.

        The force is held constant over each step (zero-order hold), so both
        integrators see the same continuous-time input and differ only by their
        truncation error. ``"euler"`` is the explicit forward Euler scheme of the
        dissertation; ``"rk4"`` the classical fourth-order Runge-Kutta scheme.

        Parameters
        ----------
        force : array_like, shape (n_steps,) or (n_signals, n_steps)
            Force samples ``F[n]`` at ``t = n dt``; a batch is integrated in one
            vectorized loop over time.
        dt : float, optional
            Time step (> 0). Default :attr:`dt` = ``1 / (200 f)``.
        method : {"euler", "rk4"}, default "euler"
        eta0, v0 : float or array_like of shape (n_signals,), default 0
            Initial displacement and velocity.

        Returns
        -------
        numpy.ndarray
            Displacement ``eta[n]`` at ``t = n dt`` (``eta[0] = eta0``), same
            shape as ``force``; ``F[n]`` acts on the step from ``t_n`` to
            ``t_{n+1}``, so the last force sample does not enter.

        Raises
        ------
        ValueError
            For a non-positive ``dt``, an unknown ``method``, non-finite input, or
            a response that diverges (the step is too large for the scheme).
        """
        dt = self.dt if dt is None else check_positive(dt, "dt")
        if method not in _METHODS:
            raise ValueError(f"`method` must be one of {_METHODS}; got {method!r}.")
        force = check_array(force, "force", ndim=(1, 2))
        if force.shape[-1] < 1:
            raise ValueError(f"`force` needs at least 1 time step; got shape {force.shape}.")
        single = force.ndim == 1
        F = force[None, :] if single else force
        n_sig, n_steps = F.shape
        eta = np.empty((n_sig, n_steps))
        x = np.broadcast_to(check_array(eta0, "eta0", ndim=(0, 1)), (n_sig,)).astype(float)
        v = np.broadcast_to(check_array(v0, "v0", ndim=(0, 1)), (n_sig,)).astype(float)
        m, k0, k2, beta = self.mass, self.k0, self.k2, self.beta

        def accel(x, v, f):
            k = k0 + k2 * x * x
            return (f - beta * k * v - k * x) / m

        eta[:, 0] = x
        with np.errstate(over="ignore", invalid="ignore"):
            if method == "euler":
                for n in range(n_steps - 1):
                    a = accel(x, v, F[:, n])
                    x, v = x + dt * v, v + dt * a
                    eta[:, n + 1] = x
            else:
                h2 = 0.5 * dt
                for n in range(n_steps - 1):
                    f = F[:, n]
                    a1 = accel(x, v, f)
                    x2, v2 = x + h2 * v, v + h2 * a1
                    a2 = accel(x2, v2, f)
                    x3, v3 = x + h2 * v2, v + h2 * a2
                    a3 = accel(x3, v3, f)
                    x4, v4 = x + dt * v3, v + dt * a3
                    a4 = accel(x4, v4, f)
                    x = x + dt / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
                    v = v + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
                    eta[:, n + 1] = x
        if not np.all(np.isfinite(eta)):
            raise ValueError(
                f"The {method} integration diverged with dt={dt!r}; use a smaller `dt` "
                f"(the default is 1/(200 f) = {self.dt!r})."
            )
        return eta[0] if single else eta

    def equilibrium_force(self, eta):
        """Return the static force that holds the mass at ``eta``: ``k(eta) eta``."""
        eta = check_array(eta, "eta")
        return self.stiffness(eta) * eta

    def step_response(
        self,
        n_steps: int,
        step: float = 0.1,
        dt: float | None = None,
        *,
        eta0: float = 0.0,
        method: str = "euler",
    ):
        """Simulate the unit step response about the equilibrium at ``eta0`` (Fig. 6.11, 6.13).

        The mass starts at rest at ``eta0`` under the force ``k(eta0) eta0``;
        at ``t = 0`` the force is raised by ``step``. The response is returned
        per unit force, ``(eta(t) - eta0) / step``.

        Parameters
        ----------
        n_steps : int
            Number of samples (>= 2).
        step : float, default 0.1
            Step size Delta F (the dissertation's 0.1); nonzero.
        dt : float, optional
            Default :attr:`dt`.
        eta0 : float, default 0
            Initial (equilibrium) displacement.
        method : {"euler", "rk4"}

        Returns
        -------
        numpy.ndarray, shape (n_steps,)
        """
        n_steps = _check_count(n_steps, "n_steps", 2)
        step = float(step)
        if not np.isfinite(step) or step == 0.0:
            raise ValueError(f"`step` must be a finite nonzero number; got {step!r}.")
        f0 = float(self.equilibrium_force(eta0))
        force = np.full(n_steps, f0 + step)
        eta = self.simulate(force, dt, method=method, eta0=eta0)
        return (eta - eta0) / step

    def impulse_response(
        self,
        n_steps: int,
        amplitude: float = 1.0,
        dt: float | None = None,
        *,
        method: str = "euler",
    ):
        """Simulate the unit impulse response from rest (Fig. 6.11).

        A discrete impulse: the force ``amplitude`` acts during the first time
        step only (the dissertation's "perturbation equal to 1.0"); returned per
        unit force, ``eta / amplitude``. This is the first-order discrete
        Volterra kernel for small amplitudes.

        Parameters
        ----------
        n_steps : int
            Number of samples (>= 2).
        amplitude : float, default 1.0
            Nonzero impulse size.
        dt : float, optional
        method : {"euler", "rk4"}

        Returns
        -------
        numpy.ndarray, shape (n_steps,)
        """
        n_steps = _check_count(n_steps, "n_steps", 2)
        amplitude = float(amplitude)
        if not np.isfinite(amplitude) or amplitude == 0.0:
            raise ValueError(f"`amplitude` must be a finite nonzero number; got {amplitude!r}.")
        force = np.zeros(n_steps)
        force[0] = amplitude
        return self.simulate(force, dt, method=method) / amplitude

    def simulator(self, dt: float | None = None, method: str = "euler") -> _Simulator:
        """Return a picklable callable ``u -> y`` for romkit.dynamics identification.

        ``u`` is (n_steps, 1) (one signal, romkit's convention) or (n_signals,
        n_steps, 1); ``y`` has the same shape.
        """
        dt = self.dt if dt is None else check_positive(dt, "dt")
        if method not in _METHODS:
            raise ValueError(f"`method` must be one of {_METHODS}; got {method!r}.")
        return _Simulator(self, dt, method)


@dataclass(frozen=True)
class _Simulator:
    system: MSDSystem
    dt: float
    method: str

    def __call__(self, u):
        u = np.asarray(u, dtype=float)
        if u.ndim == 1:
            return self.system.simulate(u, self.dt, method=self.method)
        if u.ndim == 2:
            if u.shape[1] != 1:
                raise ValueError(f"`u` must have one input column; got shape {u.shape}.")
            return self.system.simulate(u[:, 0], self.dt, method=self.method)[:, None]
        if u.ndim == 3 and u.shape[2] == 1:
            return self.system.simulate(u[:, :, 0], self.dt, method=self.method)[:, :, None]
        raise ValueError(f"`u` must be (n_steps, 1) or (n_signals, n_steps, 1); got {u.shape}.")


def _check_count(value, name: str, minimum: int) -> int:
    return check_scalar(value, name, Interval(int, minimum, None, integral_floats=True))


def force_signals(
    n_signals: int,
    n_steps: int,
    dt: float,
    *,
    A0: float,
    A1: float,
    frequency: float = 5.0,
    n_components: int = 20,
    rng=None,
):
    """Random multi-sine force histories of Eq. 6.4.

    ``s(t) = sum_i a_i cos(omega_i t + phi_i)`` with ``n_components``
    frequencies evenly spaced from ``f/2`` to ``10 f`` (for 20 components:
    2.5, 5, ..., 50 Hz, the FFT bins of a 0.4 s record), amplitudes
    ``a_i ~ U[0, omega_i]`` and phases ``phi_i ~ U[0, 2 pi]``; then, following
    the text of Sec. 6.3.1, ``s`` is shifted to zero at ``t = 0``, scaled to a
    peak-to-peak amplitude ``A0`` over the record, and ``A1 sin(pi t)`` (period
    2 s) is added:

        F(t) = A0 (s(t) - s(0)) / ptp(s) + A1 sin(pi t).

    Eq. 6.4 writes the normalization as ``A0 / sum(a_i)``; the text's
    peak-to-peak scaling is used because it makes A0 the actual input range
    that Fig. 6.14's range of linearity is compared with.

    Parameters
    ----------
    n_signals : int
        Number of signals (>= 1).
    n_steps : int
        Samples per signal at ``t = n dt`` (>= 2).
    dt : float
        Sample time (> 0).
    A0 : float
        Peak-to-peak amplitude of the multi-sine part (>= 0).
    A1 : float
        Amplitude of the slow ``sin(pi t)`` drift (any sign).
    frequency : float, default 5.0
        System frequency f in Hz (> 0).
    n_components : int, default 20
        Number N of cosines (>= 1).
    rng : numpy.random.Generator or int, optional
        Seed or generator; the result is deterministic for a given seed.

    Returns
    -------
    numpy.ndarray, shape (n_signals, n_steps)
    """
    n_signals = _check_count(n_signals, "n_signals", 1)
    n_steps = _check_count(n_steps, "n_steps", 2)
    n_components = _check_count(n_components, "n_components", 1)
    dt = check_positive(dt, "dt")
    f = check_positive(frequency, "frequency")
    A0 = check_positive(A0, "A0", strict=False)
    try:
        A1 = float(A1)
    except (TypeError, ValueError):
        raise ValueError(f"`A1` must be a number; got {A1!r}.") from None
    if not np.isfinite(A1):
        raise ValueError(f"`A1` must be finite; got {A1!r}.")
    rng = check_random_state(rng, "rng")
    t = np.arange(n_steps) * dt
    omega = 2.0 * np.pi * np.linspace(0.5 * f, 10.0 * f, n_components)
    a = rng.uniform(0.0, 1.0, size=(n_signals, n_components)) * omega
    phi = rng.uniform(0.0, 2.0 * np.pi, size=(n_signals, n_components))
    phase = omega[None, :, None] * t[None, None, :] + phi[:, :, None]
    s = np.einsum("sk,skt->st", a, np.cos(phase))
    s -= s[:, :1]
    ptp = np.ptp(s, axis=1, keepdims=True)
    scale = np.divide(A0, ptp, out=np.zeros_like(ptp), where=ptp > 0)
    return scale * s + A1 * np.sin(np.pi * t)[None, :]


def record_mae_peak_to_peak(y_true, y_pred) -> float:
    """Relative error of Sec. 6.3.2 of a whole record: MAE over the reference peak-to-peak.

    The whole record is one signal (arrays are flattened, so several output
    channels share one peak-to-peak); the metric itself is
    :func:`romkit.validation.mae_peak_to_peak`, with the same argument order
    (reference first). Not :func:`romkit.validation.relative_error`, the
    element-wise ``|q_pred - q_true| / |q_true|`` of integrated quantities.

    Parameters
    ----------
    y_true : array_like
        Reference record (e.g. the RK4 simulation).
    y_pred : array_like, same shape
        Approximation (e.g. a dynamic model's prediction).

    Returns
    -------
    float
        ``mean(|y_pred - y_true|) / ptp(y_true)``.
    """
    r = check_array(y_true, "y_true")
    p = check_array(y_pred, "y_pred")
    if p.shape != r.shape:
        raise ValueError(
            f"`y_true` and `y_pred` must have the same shape; got {r.shape} and {p.shape}."
        )
    return float(mae_peak_to_peak(r.ravel(), p.ravel()))


@dataclass(frozen=True)
class MSDStudyConfig:
    """Every choice of the Sec. 6.3 reproduction, fixed and justified here only.

    The dissertation leaves the number of cosines N, the record length and the
    kernel band partly implicit. Our reading:

    * **Two rates, one 2:1 ratio.** The system is integrated by forward Euler
      at ``dt = 1 / (200 f) = 1 ms`` (1000 Hz, Sec. 6.3.1), and "the
      simulation input and output are sampled at 500 Hz (100 f) prior to
      calculating the effective dynamics": every second integration step is
      kept (``decimation = 2``). The 500 Hz is a sampling rate of the saved
      signals, not the integration rate; the two statements do not conflict.
    * **Record length 0.4 s.** "At this sampling rate, 200 samples are required
      to span the frequency range of interest up to 50 Hz (10 f)": 200 samples
      at 500 Hz are 0.4 s, whose frequency resolution 1 / 0.4 s = 2.5 Hz is
      exactly the lowest component f / 2. The record (``n_samples = 200``,
      i.e. 400 integration steps, t = 0 ... 0.399 s) is one period of f / 2.
    * **N = 20 cosines** evenly spaced from f / 2 to 10 f: 2.5, 5, ..., 50 Hz,
      i.e. FFT bins 1..20 of the 0.4 s record, so the multi-sine part is
      periodic on the record and leaks into no other bin. The band above 50 Hz
      (up to the 250 Hz Nyquist frequency) holds only the response's own
      harmonics.
    * **The A1 drift** ``A1 sin(pi t)`` has a 2 s period, so over 0.4 s it is a
      slow ramp to ``0.95 A1`` ("deviation from a reference point"): the
      reference condition moves out of the linear range (|F| > 1.05) for
      A1 = 2, stays inside for A1 = 1.
    * **200 training signals** make the second-order effective-dynamics least
      squares problem square ("determined"), as the text states. With the
      Fig. 2.2 zero padding (P = 400 bins of 1.25 Hz) a bin has up to
      1 + 201 unknowns; ``ed_n_freq = 198`` drops the second-order pairs that
      involve the two highest bins (|m| > 198, i.e. 247.5-250 Hz, far above
      the 50 Hz excitation band), leaving at most 200 unknowns per bin for 200
      signals. ``ridge = 1e-12`` (relative) only guards the solve. 20 test
      signals as in the text (the figure captions say fifteen).
    * **Effective-dynamics processing.** Step-type kernels (the input's
      increments, the formulation of Eq. 2.9-2.10), the output extended by its
      mirror image (romkit's reading of Fig. 2.2), and prediction by the
      frequency-domain product on the padded grid (the procedure of
      Sec. 6.3.1, ``EffectiveDynamics.predict_frequency``).
    * **Time-domain models** (CV, NCF, Vol) are identified from the simulator
      at its own step (step 0.1, impulse 1.0: "very small perturbations",
      Fig. 6.11) and run at 1000 Hz; their output is then sampled at 500 Hz
      like the reference. The step response is recorded for 3 s
      (``step_kernel_steps``), longer than a record, so that its last value
      (the DC gain NCF uses for its linear steady state) has settled:
      the transient left after 3 s is exp(-zeta omega 3 s) ~ 4e-7.
      Frequency-domain models (ED, EDC, EDV, EDVC) are identified from, and
      predict, the 500 Hz signals.
    * The steady model of NCF, EDC and EDVC is the exact static solution
      :meth:`MSDSystem.steady_state` (the dissertation's "steady-state
      simulations"; a long simulation converges to it).

    Parameters
    ----------
    cases : tuple of (A0, A1) pairs
    n_train, n_test : int
    n_samples : int
        Samples per signal at the 500 Hz analysis rate.
    decimation : int
        Integration steps per analysis sample.
    n_components : int
    step_size, impulse_amplitude : float
    step_kernel_steps : int
        Length of the identified step response (integration steps).
    method : {"euler", "rk4"}
    seed : int
    ridge : float
        Relative ridge parameter of the effective-dynamics fits.
    ed_kernel : {"step", "impulse"}
    ed_tail : {"mirror", "zero", "fit"}
    ed_prediction : {"frequency", "time"}
        ``EffectiveDynamics.predict_frequency`` or ``predict``.
    ed_n_freq : int or None
        Band of the second-order kernel (``EffectiveDynamics(n_freq=...)``).
    """

    cases: tuple = ((0.1, 0.2), (0.5, 1.0), (1.0, 2.0))
    n_train: int = 200
    n_test: int = 20
    n_samples: int = 200
    decimation: int = 2
    n_components: int = 20
    step_size: float = 0.1
    impulse_amplitude: float = 1.0
    step_kernel_steps: int = 3000
    method: str = "euler"
    seed: int = 6_3
    ridge: float = 1e-12
    ed_kernel: str = "step"
    ed_tail: str = "mirror"
    ed_prediction: str = "frequency"
    ed_n_freq: int | None = 198
    system: MSDSystem = field(default_factory=MSDSystem)

    def __post_init__(self):
        for name, lo in (
            ("n_train", 1),
            ("n_test", 1),
            ("n_samples", 4),
            ("decimation", 1),
            ("n_components", 1),
            ("step_kernel_steps", 2),
        ):
            _check_count(getattr(self, name), name, lo)
        for a0, _a1 in self.cases:
            check_positive(a0, "A0", strict=False)
        if self.method not in _METHODS:
            raise ValueError(f"`method` must be one of {_METHODS}; got {self.method!r}.")
        check_positive(self.ridge, "ridge", strict=False)
        for name, allowed in (
            ("ed_kernel", ("step", "impulse")),
            ("ed_tail", ("mirror", "zero", "fit")),
            ("ed_prediction", ("frequency", "time")),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"`{name}` must be one of {allowed}; got {getattr(self, name)!r}.")

    @property
    def dt(self) -> float:
        """Integration step, ``1 / (200 f)``."""
        return self.system.dt

    @property
    def sample_dt(self) -> float:
        """Analysis sample time, ``decimation * dt`` (2 ms, 500 Hz)."""
        return self.decimation * self.system.dt

    @property
    def n_steps(self) -> int:
        """Integration steps per signal, ``n_samples * decimation``."""
        return self.n_samples * self.decimation

    def quick(self) -> MSDStudyConfig:
        """Return the ``--quick`` variant: same code path, fewer signals.

        Half the training signals with half the second-order band (so the EDV
        system stays determined: at most 100 unknowns per bin) and 5 test
        signals (the first 5 of the full study's).
        """
        n_freq = None if self.ed_n_freq is None else self.ed_n_freq // 2 - 1
        return replace(
            self, n_test=min(self.n_test, 5), n_train=max(1, self.n_train // 2), ed_n_freq=n_freq
        )
