"""Jet amplification factors on the vehicle (Eq. 1.1) and the SVM gain/loss boundary.

K_F = (F_j + F_ji) / F_j (Eq. 1.1): F_j is the ideal-jet thrust contribution (normal
force along +z, its lift component, or its pitch moment about the c.g.) and F_ji
the change of the aerodynamic load when the jet-interaction pressure
(:class:`~fsji_cases.jet_interaction.JetInteractionModifier`) is switched on at the
same flight state and deformation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fsji_cases.jet_interaction._gas import JetConditions
from fsji_cases.vehicle.aero import JetState

__all__ = ["AmplificationResult", "SVMBoundaryFit", "amplification_factors", "fit_linear_svm"]


@dataclass(frozen=True)
class AmplificationResult:
    """Loads of one jet at one state (N, N m) and their amplification factors (Eq. 1.1)."""

    thrust_normal: float
    thrust_moment: float
    thrust_lift: float
    ji_normal: float
    ji_moment: float
    ji_lift: float
    k_normal: float
    k_moment: float
    k_lift: float


def amplification_factors(
    aero,
    nozzle,
    *,
    mach,
    p_inf,
    T_inf,
    alpha,
    p0,
    T0=300.0,
    eta=None,
    gamma_jet=1.4,
    x_cg=None,
    off=None,
) -> AmplificationResult:
    """Amplification factors K_F = (F_j + F_ji)/F_j (Eq. 1.1) of one jet at one flight state.

    Parameters
    ----------
    aero : AeroModel
        Built with ``pressure_modifier=JetInteractionModifier(...)``.
    nozzle : Nozzle
        ``x``, ``direction`` (exhaust, body axes x aft, z up), ``exit_diameter``.
    mach, p_inf, T_inf, alpha : float
        Flight state (alpha in rad).
    p0, T0 : float
        Jet total pressure (Pa, > 0) and temperature (K).
    eta : array_like, optional
        Modal amplitudes (deformed vehicle).
    x_cg : float, optional
        Moment centre; default ``aero.vehicle.x_cg`` if present.
    off : AeroLoads, optional
        Precomputed jet-off loads at the same state (saves one evaluation).

    Returns
    -------
    AmplificationResult
        A factor whose ideal-jet load is zero (``k_moment`` of a jet at the moment
        centre, e.g. the divert jets at 50 % L; ``k_normal`` of an axial jet) is
        NaN: K_F is undefined there, while the ``ji_*`` loads still are.

    Raises
    ------
    ValueError
        If ``nozzle.direction`` is not a finite nonzero vector.
    """
    jet = JetConditions(float(p0), float(T0), float(nozzle.exit_diameter), gamma=gamma_jet)
    if x_cg is None:
        x_cg = float(getattr(getattr(aero, "vehicle", None), "x_cg", 1.5))
    d = np.asarray(nozzle.direction, float)
    norm = float(np.linalg.norm(d)) if d.shape == (3,) else math.nan
    if not (math.isfinite(norm) and norm > 0.0):
        raise ValueError(
            f"`nozzle.direction` must be a finite nonzero 3-vector; got {nozzle.direction!r}."
        )
    d = d / norm
    thrust = jet.thrust(p_inf)
    fz, fx_aft = -thrust * d[2], -thrust * d[0]
    m_j = fz * (x_cg - float(nozzle.x))
    ca, sa = math.cos(alpha), math.sin(alpha)
    # lift: z-force cos(a) minus the aft force's component... L = N cos a - A sin a (A aft)
    l_j = fz * ca - fx_aft * sa
    if off is None:
        off = aero.loads(mach, p_inf, T_inf, alpha, 0.0, eta, None)
    on = aero.loads(
        mach, p_inf, T_inf, alpha, 0.0, eta, None, jets=[JetState(nozzle, p0, T0, gamma_jet)]
    )
    dn = float(on.normal_force - off.normal_force)
    dm = float(on.pitch_moment - off.pitch_moment)
    da = float(on.axial_force - off.axial_force)
    dl = dn * ca - da * sa
    return AmplificationResult(
        thrust_normal=fz,
        thrust_moment=m_j,
        thrust_lift=l_j,
        ji_normal=dn,
        ji_moment=dm,
        ji_lift=dl,
        k_normal=_ratio(fz + dn, fz),
        k_moment=_ratio(m_j + dm, m_j),
        k_lift=_ratio(l_j + dl, l_j),
    )


def _ratio(num: float, den: float) -> float:
    """``num / den``, NaN where the ideal-jet load ``den`` vanishes (K_F undefined)."""
    return num / den if abs(den) > 1e-12 * max(abs(num), 1.0) else math.nan


@dataclass(frozen=True)
class SVMBoundaryFit:
    """Linear SVM separating amplification (K > 1) from loss (K < 1).

    The boundary is ``sum_i coef[i] * x_i + intercept = 0`` in the raw feature units
    (``features``), positive on the amplification side.
    """

    features: tuple
    coef: np.ndarray
    intercept: float
    accuracy: float
    n_gain: int
    n_loss: int

    def decision(self, X):
        """Signed decision value in raw units (> 0: amplification side)."""
        return np.asarray(X, float) @ self.coef + self.intercept


def fit_linear_svm(
    df: pd.DataFrame, features, target: str, *, threshold: float = 1.0, C: float = 10.0
) -> SVMBoundaryFit | None:
    """Fit a linear SVM (scikit-learn ``SVC(kernel="linear")``) to ``target > threshold``.

    Features are standardized for the fit and the classes weighted by their inverse
    frequency (``class_weight="balanced"``: losses are rare in our maps); the returned
    boundary is in raw units. Returns None when every sample is on the same side (no
    boundary exists).
    """
    from sklearn.svm import SVC

    X = df[list(features)].to_numpy(float)
    y = (df[target].to_numpy(float) > threshold).astype(int)
    n_gain = int(y.sum())
    n_loss = int(y.size - n_gain)
    if n_gain == 0 or n_loss == 0:
        return None
    mu, sd = X.mean(axis=0), X.std(axis=0)
    sd[sd == 0] = 1.0
    clf = SVC(kernel="linear", C=C, class_weight="balanced").fit((X - mu) / sd, y)
    w = clf.coef_.ravel() / sd
    b = float(clf.intercept_[0] - np.sum(clf.coef_.ravel() * mu / sd))
    acc = float(np.mean(clf.predict((X - mu) / sd) == y))
    return SVMBoundaryFit(tuple(features), w, b, acc, n_gain, n_loss)
