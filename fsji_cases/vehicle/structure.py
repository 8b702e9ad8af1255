"""Free-free bending modes of the vehicle from Hermite (Euler-Bernoulli) beam elements.

Configuration 1 has uniform bending stiffness; Configuration 2 the representative
non-uniform distribution of dissertation Fig. 7.1 (stiffer around the forward
payload and control section, softer around the aft solid-rocket section), whose
first bending mode bends about a point aft of mid-length. Intermediate
configurations blend the two sets of mode shapes with Eq. 7.1. The stiffness is
scaled so that the first bending frequency equals ``f1_hz``; the mass stays the
uniform 85 kg of Table 3.1. Modes are mass-normalized: ``int m phi_i phi_j dx =
delta_ij`` (consistent FE mass matrix), so the modal equations are
``eta_ddot + 2 zeta omega eta_dot + omega^2 eta = Q`` (Eq. 2.2, mean axes).

Sign convention: each mode is scaled so that its nose-tip deflection
``phi_i(0)`` is positive (a positive modal amplitude bends the nose up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from romkit.utils import Interval, Options, check_positive, check_scalar, validate_params

__all__ = [
    "BASELINE_F1_HZ",
    "BeamStructure",
    "Modes",
    "config2_stiffness",
    "f1_for_stiffness_percent",
]

#: First bending frequency of the baseline vehicle (Table 3.1) = 100 % stiffness.
BASELINE_F1_HZ = 25.0


def config2_stiffness(xi) -> np.ndarray:
    """Return the normalized bending stiffness EI(x)/max EI of Configuration 2 (Fig. 7.1 stand-in).

    ``EI/EI_max = 0.25 + 0.75 * (1 - tanh((xi - 0.45)/0.12)) / 2``, ``xi = x/L``:
    about 1 over the forward 40 % of the body, 0.25 over the aft half. Fig. 7.1 is
    only given as a picture; this smooth step reproduces its stated effect (first
    bending about a point aft of mid-length).
    """
    xi = np.asarray(xi, dtype=float)
    return 0.25 + 0.75 * 0.5 * (1.0 - np.tanh((xi - 0.45) / 0.12))


def f1_for_stiffness_percent(percent, base_hz: float = BASELINE_F1_HZ) -> float:
    """First bending frequency for a stiffness of ``percent`` % of a reference vehicle.

    Frequency scales with the square root of stiffness (same mass distribution):
    ``f1 = base_hz sqrt(percent / 100)``.

    Parameters
    ----------
    percent : float
        Bending stiffness in % of the reference (> 0).
    base_hz : float, default :data:`BASELINE_F1_HZ` (25 Hz)
        First bending frequency at 100 %.

    Returns
    -------
    float
        First bending frequency (Hz).

    Notes
    -----
    The dissertation uses two different 100 % references, and this function
    cannot tell them apart:

    - the baseline vehicle of Table 3.1 / Sec. 7.1 has its first bending mode at
      25 Hz; this is the default (``BeamStructure.stiffness_percent_`` and
      ``Modes.stiffness_percent`` are relative to it);
    - Table 7.4 (the stability study, Sec. 7.3) pairs 10-100 % "baseline
      stiffness" with 13-40 Hz, i.e. a 40 Hz reference (40 sqrt(0.1) = 12.6 Hz).
      :mod:`fsji_cases.studies.stability` therefore passes ``base_hz=40``; its
      "% stiffness" is NOT comparable with ``stiffness_percent_`` (100 % there is
      256 % of the 25 Hz baseline).

    Callers reproducing Table 7.4 must pass ``base_hz=40`` explicitly.
    """
    p = check_positive(percent, "percent")
    b = check_positive(base_hz, "base_hz")
    return float(b * np.sqrt(p / 100.0))


@dataclass(frozen=True)
class Modes:
    """Mass-normalized free-free bending modes (rigid modes removed).

    Attributes
    ----------
    freqs_hz : ndarray (k,)
        Natural frequencies (Hz).
    x_nodes : ndarray (n_nodes,)
        Beam node stations (m from the nose tip).
    shapes : ndarray (n_nodes, k)
        Deflection ``phi_i`` at the nodes (m / sqrt(kg); w > 0 up).
    slopes : ndarray (n_nodes, k)
        Slope ``dphi_i/dx`` at the nodes (1 / sqrt(kg)).
    damping_ratio : ndarray (k,)
        Modal damping ratios.
    config : int
        1 (uniform EI) or 2 (representative EI), the end points of the blend.
    sigma : float
        Eq. 7.1 blend parameter (0 = Configuration 1, 1 = Configuration 2).
    stiffness_percent : float
        Stiffness relative to the 25 Hz baseline of the same distribution
        (``100 (f1/25)^2``, Table 3.1). Not the "% baseline stiffness" of
        Table 7.4, whose 100 % is 40 Hz (see :func:`f1_for_stiffness_percent`).
    ei_max : float
        Peak bending stiffness EI (N m^2) of the scaled distribution (for
        ``sigma`` strictly between 0 and 1, that of the Configuration 1 end point).
    mass_per_length : float
        kg/m.
    """

    freqs_hz: np.ndarray
    x_nodes: np.ndarray
    shapes: np.ndarray
    slopes: np.ndarray
    damping_ratio: np.ndarray
    config: int
    sigma: float
    stiffness_percent: float
    ei_max: float
    mass_per_length: float

    @property
    def n_modes(self) -> int:
        """Number of elastic modes."""
        return int(self.freqs_hz.shape[0])

    @property
    def omegas(self) -> np.ndarray:
        """Circular frequencies (rad/s)."""
        return 2.0 * np.pi * self.freqs_hz

    @property
    def generalized_stiffness(self) -> np.ndarray:
        """Diagonal modal stiffness ``omega^2`` (mass-normalized modes)."""
        return self.omegas**2

    def at(self, x):
        """Mode deflections and slopes at stations ``x`` (Hermite interpolation).

        Parameters
        ----------
        x : float or array_like (n,)
            Stations in [0, L] (m).

        Returns
        -------
        phi, dphi : ndarray
            Shape (k,) for a scalar ``x``, else (n, k).
        """
        xa = np.asarray(x, dtype=float)
        xs = np.atleast_1d(xa)
        xn = self.x_nodes
        if not np.all(np.isfinite(xs)) or np.any(xs < xn[0] - 1e-9) or np.any(xs > xn[-1] + 1e-9):
            raise ValueError(f"`x` must lie within [{xn[0]}, {xn[-1]}] m; got {x!r}.")
        e = np.clip(np.searchsorted(xn, xs, side="right") - 1, 0, len(xn) - 2)
        h = xn[e + 1] - xn[e]
        s = ((xs - xn[e]) / h)[:, None]
        w0, w1 = self.shapes[e], self.shapes[e + 1]
        t0, t1 = self.slopes[e], self.slopes[e + 1]
        hh = h[:, None]
        n1 = 1 - 3 * s**2 + 2 * s**3
        n2 = hh * (s - 2 * s**2 + s**3)
        n3 = 3 * s**2 - 2 * s**3
        n4 = hh * (-(s**2) + s**3)
        phi = n1 * w0 + n2 * t0 + n3 * w1 + n4 * t1
        d1 = (-6 * s + 6 * s**2) / hh
        d2 = 1 - 4 * s + 3 * s**2
        d3 = (6 * s - 6 * s**2) / hh
        d4 = -2 * s + 3 * s**2
        dphi = d1 * w0 + d2 * t0 + d3 * w1 + d4 * t1
        if xa.ndim == 0:
            return phi[0], dphi[0]
        return phi, dphi

    def deflection(self, eta, x):
        """Elastic deflection ``w(x) = sum_i phi_i(x) eta_i`` (Eq. 2.1), m."""
        phi, _ = self.at(x)
        return phi @ np.asarray(eta, dtype=float)

    def eta_for_tip_deflection(self, fraction: float, length: float, mode: int = 0) -> np.ndarray:
        """Modal amplitudes giving a nose-tip deflection of ``fraction * length``.

        Parameters
        ----------
        fraction : float
            Tip deflection as a fraction of the vehicle length (0.05 = 5 % L, the
            dissertation's "% tip deflection, % L_ref"); positive = nose up.
        length : float
            Vehicle length (m).
        mode : int, default 0
            Mode used (0 = first bending).
        """
        if not 0 <= mode < self.n_modes:
            raise ValueError(f"`mode` must be in [0, {self.n_modes}); got {mode}.")
        frac = float(fraction)
        if not np.isfinite(frac):
            raise ValueError(f"`fraction` must be a finite number; got {fraction!r}.")
        length = check_positive(length, "length")
        eta = np.zeros(self.n_modes)
        eta[mode] = frac * length / self.shapes[0, mode]
        return eta


#: Parameter constraints of :class:`BeamStructure` (romkit.utils.validate_params).
_BEAM_CONSTRAINTS = {
    "config": [Options((1, 2))],
    "sigma": [Interval(float, 0.0, 1.0)],
    "f1_hz": [Interval(float, 0.0, None, closed="neither")],
    "n_elements": [Interval(int, 4, None, integral_floats=True)],
}


class BeamStructure:
    """Free-free Hermite beam model of the vehicle (uniform mass).

    Parameters
    ----------
    vehicle : Vehicle
        Supplies ``length`` and ``mass`` (uniformly distributed).
    config : {1, 2}, default 1
        1: uniform EI; 2: :func:`config2_stiffness` (Fig. 7.1).
    sigma : float in [0, 1], default 0
        Blend of Eq. 7.1 between Configuration 1 (0) and 2 (1) mode shapes; when
        ``sigma > 0`` the result is the blend whatever ``config`` says.
    f1_hz : float, default 25
        Target first bending frequency; the stiffness is scaled to it (Table 3.1:
        25 Hz; Sec. 7.1 studies 25-40 Hz; Table 7.4 10-100 % stiffness).
    n_elements : int, default 40
    damping_ratio : float or sequence, default 0.02
        Modal damping ratio(s) (not given in the dissertation; 2 % is a typical
        structural value).

    Examples
    --------
    >>> from fsji_cases.vehicle import Vehicle, BeamStructure
    >>> m = BeamStructure(Vehicle.baseline()).modes(3)
    >>> [round(float(f), 1) for f in m.freqs_hz]
    [25.0, 68.9, 135.1]
    """

    def __init__(self, vehicle, config=1, sigma=0.0, f1_hz=25.0, n_elements=40, damping_ratio=0.02):
        self.vehicle = vehicle
        self.config = config
        self.sigma = sigma
        self.f1_hz = f1_hz
        self.n_elements = n_elements
        self.damping_ratio = damping_ratio
        self.length_ = check_positive(getattr(vehicle, "length", None), "vehicle.length")
        self.mass_ = check_positive(getattr(vehicle, "mass", None), "vehicle.mass")
        p = validate_params(
            {"config": config, "sigma": sigma, "f1_hz": f1_hz, "n_elements": n_elements},
            _BEAM_CONSTRAINTS,
            owner="BeamStructure",
        )
        self.sigma_ = p["sigma"]
        self.f1_hz_ = p["f1_hz"]
        self.n_elements_ = p["n_elements"]
        self.stiffness_percent_ = 100.0 * (self.f1_hz_ / BASELINE_F1_HZ) ** 2

    # -- FE ------------------------------------------------------------------
    def stiffness_distribution(self, config: int) -> np.ndarray:
        """Return the normalized EI of each element (max 1) for configuration 1 or 2."""
        ne = self.n_elements_
        xi = (np.arange(ne) + 0.5) / ne
        return np.ones(ne) if config == 1 else config2_stiffness(xi)

    def _matrices(self, ei: np.ndarray):
        ne = self.n_elements_
        le = self.length_ / ne
        mpl = self.mass_ / self.length_
        ndof = 2 * (ne + 1)
        K = np.zeros((ndof, ndof))
        M = np.zeros((ndof, ndof))
        l = le
        k0 = (
            np.array(
                [
                    [12, 6 * l, -12, 6 * l],
                    [6 * l, 4 * l * l, -6 * l, 2 * l * l],
                    [-12, -6 * l, 12, -6 * l],
                    [6 * l, 2 * l * l, -6 * l, 4 * l * l],
                ]
            )
            / l**3
        )
        m0 = (
            mpl
            * l
            / 420.0
            * np.array(
                [
                    [156, 22 * l, 54, -13 * l],
                    [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                    [54, 13 * l, 156, -22 * l],
                    [-13 * l, -3 * l * l, -22 * l, 4 * l * l],
                ]
            )
        )
        for e in range(ne):
            sl = slice(2 * e, 2 * e + 4)
            K[sl, sl] += ei[e] * k0
            M[sl, sl] += m0
        return K, M

    def _solve(self, config: int, n_modes: int):
        """Elastic modes (DOF vectors, mass-normalized), scaled to ``f1_hz``."""
        from scipy.linalg import eigh

        ei = self.stiffness_distribution(config)
        K, M = self._matrices(ei)
        w2, vec = eigh(K, M)
        # two rigid modes (heave, pitch) have w2 ~ 0: drop them by magnitude
        w2_scale = np.max(np.abs(w2))
        elastic = np.where(w2 > 1e-8 * w2_scale)[0]
        if elastic.size < n_modes:
            raise ValueError(
                f"`n_modes` must be <= {elastic.size} for n_elements={self.n_elements_}; "
                f"got {n_modes}."
            )
        idx = elastic[:n_modes]
        vec = vec[:, idx]
        omega = np.sqrt(w2[idx])
        scale = (2.0 * np.pi * self.f1_hz_ / omega[0]) ** 2  # EI multiplier
        omega = omega * np.sqrt(scale)
        signs = np.where(vec[0] < 0, -1.0, 1.0)
        return vec * signs, omega / (2.0 * np.pi), M, scale * ei.max()

    def modes(self, n_modes: int = 3) -> Modes:
        """Free-free bending modes.

        Parameters
        ----------
        n_modes : int, default 3
            Number of elastic modes (the dissertation uses 3).

        Returns
        -------
        Modes
        """
        n_modes = check_scalar(
            n_modes, "n_modes", Interval(int, 1, None, integral_floats=True), owner="modes"
        )
        zeta = np.broadcast_to(np.asarray(self.damping_ratio, dtype=float), (n_modes,)).copy()
        if not np.all(np.isfinite(zeta)) or np.any(zeta < 0):
            raise ValueError(
                f"`damping_ratio` must be finite and >= 0; got {self.damping_ratio!r}."
            )
        s = self.sigma_
        if s == 0.0 or (s == 1.0):
            cfg = 2 if s == 1.0 else self.config
            vec, freqs, _, ei_max = self._solve(cfg, n_modes)
        else:
            cfg = 1
            v1, f1, M, ei_max = self._solve(1, n_modes)
            v2, f2, _, _ = self._solve(2, n_modes)
            vec = v1 + s * (v2 - v1)  # Eq. 7.1
            vec = vec / np.sqrt(np.einsum("ik,ij,jk->k", vec, M, vec))  # re-mass-normalize
            freqs = f1 + s * (f2 - f1)
            freqs[0] = self.f1_hz_
        x_nodes = np.linspace(0.0, self.length_, self.n_elements_ + 1)
        shapes = np.ascontiguousarray(vec[0::2])
        slopes = np.ascontiguousarray(vec[1::2])
        return Modes(
            freqs_hz=np.asarray(freqs, dtype=float),
            x_nodes=x_nodes,
            shapes=shapes,
            slopes=slopes,
            damping_ratio=zeta,
            config=int(cfg if s in (0.0, 1.0) else self.config),
            sigma=s if s > 0 else (1.0 if cfg == 2 else 0.0),
            stiffness_percent=self.stiffness_percent_,
            ei_max=float(ei_max),
            mass_per_length=self.mass_ / self.length_,
        )
