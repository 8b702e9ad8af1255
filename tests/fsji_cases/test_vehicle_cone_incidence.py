"""The ``cone-*`` incidence options of the 3-D stand-in (AeroModel3D).

They replace the Newtonian increment by the tangent cone at the local inclination on part of
the nose (and flare); these tests hold them to their definition, to the shipped 3-D Euler
where they are meant to be closer than the default, and to the bounds the default keeps.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from fsji_cases.vehicle import AeroModel
from fsji_cases.vehicle.aero3d import AeroModel3D
from fsji_cases.vehicle.geometry import Vehicle
from fsji_cases.vehicle.unsteady import UnsteadyLoads

P, T = 4500.0, 217.0
CONE = ("cone-leeward-nose", "cone-leeward", "cone-nose")


@pytest.fixture(scope="module")
def euler():
    """Shipped 3-D Euler (coarse grid) against the default and the cone options, inviscid."""
    from fsji_cases.cfd._body3d import load_body3d, model_comparison

    raw = load_body3d()
    cases = raw["body3d_cases"]
    coarse = cases.sort_values("n_cells").groupby("alpha_deg").head(1)
    v = Vehicle.baseline()
    models = {"default": AeroModel3D(v, crossflow=False)}
    models.update({k: AeroModel3D(v, crossflow=False, incidence=k) for k in CONE})
    return model_comparison(raw["body3d_surface"], coarse, models)


def _nose_share(sec):
    out = {}
    for (alpha, src), h in sec.groupby(["alpha_deg", "source"]):
        h = h.sort_values("x")
        out[alpha, src] = float(np.interp(0.39, h["x"], h["CN_cum"]))
    return out


@pytest.mark.parametrize("incidence", CONE)
def test_cone_options_change_only_their_panels(incidence):
    """Same pressures as the default at alpha 0 and off the panels each option names; on
    those, the tangent-cone / Prandtl-Meyer kernel of the local inclination (exact kernels)."""
    v = Vehicle.baseline()
    kw = dict(n_x=40, n_phi=16, crossflow=False, tabulated=False)
    ref = AeroModel3D(v, **kw)
    m = AeroModel3D(v, incidence=incidence, **kw)
    np.testing.assert_allclose(
        m.loads(3.0, P, T, 0.0).panel_pressure, ref.loads(3.0, P, T, 0.0).panel_pressure, rtol=1e-12
    )
    alpha, beta = math.radians(12.0), math.radians(4.0)
    st = m.panel_state(3.0, P, T, alpha, beta)
    p = m.loads(3.0, P, T, alpha, beta=beta).panel_pressure
    p_ref = ref.loads(3.0, P, T, alpha, beta=beta).panel_pressure
    nb, s, s0 = m._n_body, st.sin_d[: m._n_body], m._sin_body
    nose = np.arange(nb) < m._n_nose
    assert 0 < m._n_nose < nb
    if incidence == "cone-leeward-nose":
        mask = nose & (s < s0)
    elif incidence == "cone-leeward":
        mask = (s0 > 1e-9) & (s < s0)
        assert np.any(mask & ~nose)  # the flare's leeward side too
    else:
        mask = nose
    local = AeroModel.steady_pressure_ratio(m, 3.0, np.arcsin(s[mask])) * P
    np.testing.assert_allclose(p[:nb][mask], local, rtol=1e-12)
    np.testing.assert_allclose(p[:nb][~mask], p_ref[:nb][~mask], rtol=1e-12)
    np.testing.assert_allclose(p[nb:], p_ref[nb:], rtol=1e-12)  # fins
    if incidence != "cone-nose":  # leeward only: continuous at delta = delta_0, lower there
        assert np.all(p[:nb][mask] <= p_ref[:nb][mask] * (1 + 1e-12))


def test_nose_leeward_cone_is_closer_to_the_euler_nose(euler):
    """Regenerated from the shipped Euler: with the nose leeward at the tangent cone of its
    local inclination the nose's share of C_N is within 10 % of the Euler's at 5 / 10 / 20 deg
    (the default is 31 % low), its circumferential Cp at x/L = 0.065 is closer (RMS), and C_A
    is closer at 10 and 20 deg; adding the flare leeward (cone-leeward) lowers C_A further."""
    nose = _nose_share(euler["body3d_sections"])
    loads = euler["body3d_loads"].set_index("alpha_deg")
    st = euler["body3d_stations"]
    for alpha in (5.0, 10.0, 20.0):
        cfd = nose[alpha, "cfd"]
        assert nose[alpha, "cone-leeward-nose"] == pytest.approx(cfd, rel=0.10)
        assert nose[alpha, "default"] < 0.75 * cfd
        g = st[(st["alpha_deg"] == alpha) & (st["station"] == 0.065)]

        def rms(label, g=g):
            return float(np.sqrt(np.mean((g[f"cp_{label}"] - g["cp_cfd"]) ** 2)))

        assert rms("cone-leeward-nose") < 0.7 * rms("default")
        if alpha >= 10.0:
            r = loads.loc[alpha]
            err = {k: abs(r[f"CA_{k}"] - r["CA_cfd"]) for k in ("default", *CONE)}
            assert err["cone-leeward-nose"] < err["default"]
            assert err["cone-leeward"] < err["cone-leeward-nose"]


def test_cone_nose_moves_the_centre_of_pressure_forward(euler):
    """The tangent cone on both sides of the nose raises the nose share above the Euler's
    (+10-20 %) and brings -C_m/C_N at 5 and 10 deg from the default's 12 / 10 % toward the
    Euler's 3 / -1 %."""
    nose = _nose_share(euler["body3d_sections"])
    loads = euler["body3d_loads"].set_index("alpha_deg")
    for alpha in (5.0, 10.0):
        r = loads.loc[alpha]
        sm = {k: -r[f"Cm_{k}"] / r[f"CN_{k}"] for k in ("cfd", "default", "cone-nose")}
        assert abs(sm["cone-nose"] - sm["cfd"]) < 0.5 * abs(sm["default"] - sm["cfd"])
        assert 1.05 < nose[alpha, "cone-nose"] / nose[alpha, "cfd"] < 1.25


@pytest.mark.parametrize("incidence", CONE)
def test_cone_options_keep_the_slender_body_slope_band(incidence):
    """Small-incidence C_N slope of the pointed ogive-cylinder (L/D 23) within 50 % of slender-
    body theory (the default: Cp_max / 2 of it; these options use the tangent cone's slope on
    the nose, 1.08-1.5x), i.e. no strip-theory lift (local inclination: 8-13x)."""
    og = Vehicle._make("ogive", flare=False, fins=())
    sbt = 2.0 * math.pi * og.radius_body**2 / og.s_ref
    m = AeroModel3D(og, incidence=incidence, crossflow=False)
    for mach in (2.0, 3.0):
        da = 1e-4
        slope = (m.loads(mach, P, T, da).CN - m.loads(mach, P, T, -da).CN) / (2 * da)
        assert 1.0 < slope / sbt < 1.55


@pytest.mark.parametrize("incidence", CONE)
def test_rigid_rotation_and_unsteady_path(incidence):
    """A rigid nose-up 'mode' theta equals flight at alpha + theta, and UnsteadyLoads without
    memory at a constant state equals the steady loads (the vectorized path of the option)."""
    from _vehicle_modes import rigid_rotation_mode

    v = Vehicle.baseline()
    c, th = 0.1, 0.05
    modes = rigid_rotation_mode(c)
    m = AeroModel3D(v, modes, n_x=40, n_phi=12, incidence=incidence)
    alpha = math.radians(6.0)
    de = m.loads(3.0, P, T, alpha, eta=[th / c])
    rot = m.loads(3.0, P, T, alpha + th)
    cth, sth = math.cos(th), math.sin(th)
    assert de.force[0] == pytest.approx(rot.force[0] * cth + rot.force[2] * sth, rel=1e-9)
    assert de.force[2] == pytest.approx(rot.force[2] * cth - rot.force[0] * sth, rel=1e-9)
    u = pd.DataFrame(
        {"altitude": [21300.0] * 3, "mach": 3.0, "alpha": alpha, "beta": 0.03, "eta_0": th / c}
    )
    sim = UnsteadyLoads(m, memory=False, jet_transient=None).simulate(u, dt=1e-4)
    ld = m.loads_altitude(21300.0, 3.0, alpha, 0.03, eta=[th / c])
    for k in ("C_X", "C_Y", "C_Z", "C_MY", "C_MZ"):
        assert sim[k].iloc[-1] == pytest.approx(ld.coefficients[k], rel=1e-9)
