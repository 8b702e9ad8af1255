"""The one vehicle factory of the studies: name -> vehicle, beam modes and aerodynamics."""

from __future__ import annotations

import functools

__all__ = ["VEHICLES", "make_vehicle", "vehicle_model"]

#: Vehicle names the studies know: the finless cone-cylinder-flare baseline
#: (Table 3.1, Fig. 3.1) and the finned ogive-cylinder (Fig. 3.3).
VEHICLES = ("baseline", "finned")


def make_vehicle(name: str):
    """Build the :class:`~fsji_cases.vehicle.geometry.Vehicle` called ``name``.

    Raises
    ------
    ValueError
        If ``name`` is not one of :data:`VEHICLES`.
    """
    from fsji_cases.vehicle.geometry import Vehicle

    if name == "baseline":
        return Vehicle.baseline()
    if name == "finned":
        return Vehicle.finned()
    raise ValueError(f"`vehicle` must be one of {', '.join(VEHICLES)}; got {name!r}.")


@functools.lru_cache(maxsize=16)
def vehicle_model(
    name: str,
    *,
    f1_hz: float = 25.0,
    n_modes: int = 1,
    n_x: int = 60,
    n_phi: int = 16,
    config: int = 1,
    sigma: float = 0.0,
    damping_ratio: float = 0.02,
    jet_interaction: bool = False,
):
    """Vehicle, free-free beam modes and aerodynamic model, cached per process.

    Parameters
    ----------
    name : {"baseline", "finned"}
    f1_hz : float, default 25
        First bending frequency of the beam.
    n_modes : int, default 1
    n_x, n_phi : int
        Aerodynamic panel grid.
    config : {1, 2}, default 1
        Stiffness distribution (Configuration 1 uniform, 2 of Fig. 7.1).
    sigma : float, default 0
        Blend of the mode shapes of Configurations 1 and 2 (Eq. 7.1).
    damping_ratio : float, default 0.02
    jet_interaction : bool, default False
        Add the semi-empirical jet-interaction pressures (a default
        :class:`~fsji_cases.jet_interaction.JetInteractionModifier`).

    Returns
    -------
    (Vehicle, modes, AeroModel)
    """
    from fsji_cases.vehicle.aero import AeroModel
    from fsji_cases.vehicle.structure import BeamStructure

    veh = make_vehicle(name)
    modifier = None
    if jet_interaction:
        from fsji_cases.jet_interaction import JetInteractionModifier

        modifier = JetInteractionModifier()
    modes = BeamStructure(
        veh, config=config, sigma=sigma, f1_hz=f1_hz, damping_ratio=damping_ratio
    ).modes(n_modes)
    aero = AeroModel(veh, modes, n_x=n_x, n_phi=n_phi, pressure_modifier=modifier)
    return veh, modes, aero
