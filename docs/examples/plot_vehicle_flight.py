"""
A flexible vehicle flight after an attitude-jet pulse
=====================================================

The slender vehicle of dissertation Table 3.1 at Mach 3 and 12.2 km (40 kft),
trimmed, then kicked by the short attitude-jet pulse of Table 7.1 (Eq. 7.3).
Shock-expansion + piston-theory aerodynamics (an engineering-level model, not
the dissertation's CFD) and three free-free beam modes with a 25 Hz first
bending frequency; the rigid vehicle is flown alongside.
"""

import matplotlib.pyplot as plt

from fsji_cases.vehicle import AeroModel, BeamStructure, Vehicle
from fsji_cases.vehicle.flight import DACSPulse, FlightSimulator

veh = Vehicle.baseline()
modes = BeamStructure(veh, config=1, f1_hz=25.0).modes(3)
aero = AeroModel(veh, modes, n_x=50, n_phi=24)
runs = {}
for name, elastic in (("elastic, 25 Hz", True), ("rigid", False)):
    sim = FlightSimulator(
        veh, aero, modes, elastic=elastic, jet_schedule=DACSPulse.table_7_1("short")
    )
    runs[name] = sim.simulate(0.8, 1e-3, sim.trim(3.0, 12192.0), integrator="rk4-if")
    peak = runs[name][["normal_accel_g", "alpha_deg"]].abs().max()
    print(
        f"{name}: peak normal acceleration {peak.normal_accel_g:.1f} g, "
        f"peak angle of attack {peak.alpha_deg:.2f} deg"
    )

fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), layout="constrained")
for name, df in runs.items():
    kw = {"color": "k", "ls": "--"} if name == "rigid" else {"color": "tab:blue"}
    axes[0].plot(df.t, df.normal_accel_g, label=name, **kw)
    axes[1].plot(df.t, df.alpha_deg, **kw)
    axes[2].plot(df.t, 1e3 * df.tip_deflection, **kw)
axes[0].set_ylabel("normal acceleration (g)")
axes[1].set_ylabel("angle of attack (deg)")
axes[2].set_ylabel("nose-tip deflection (mm)")
for ax in axes:
    ax.set_xlabel("time (s)")
    ax.grid(alpha=0.3)
axes[0].legend()
fig.suptitle("Mach 3, 12.2 km, short attitude-jet pulse (Table 7.1)")
plt.show()
