"""CFD reference level: rhoCentralFoam (OpenFOAM) cases generated, run and read through foamlib.

Optional: the driver needs ``pip install 'fsji-romkit[cfd]'`` (foamlib) and an OpenFOAM
installation (``apt-get install openfoam``); the compact results of the shipped
database (``fsji_cases/cfd/data``) are read with pandas alone, so ``fsji reproduce
cfd`` works everywhere. Every solution is a 2-D planar or axisymmetric Euler (or
laminar) solution on this project's grids, except one 3-D Euler family (the body at
incidence, ``_body3d``); none is the dissertation's 3-D RANS.

- :class:`WallCase`, :func:`write_case`, :func:`run_case`, :func:`run_cases`,
  :func:`read_surface`: the driver (``_cases``);
- :func:`planar_profile_case`, :func:`vehicle_axisymmetric_case`,
  :func:`shock_expansion_2d`, :func:`panel_kernel_ratio`: validation cases and the
  engineering references (``_validation``);
- :func:`slot_jet_case`, :func:`model_profile`: the flat-plate slot jet (``_slotjet``);
- :func:`indicial_case`, :func:`indicial_cases`: Transient 1, the flat plate given a
  step in incidence by a frame change, with the linear exact solution and the local
  indicial model (``_indicial``);
- :func:`database_cases`, :func:`run_database`, :func:`build_tables`,
  :func:`load_shipped`, :func:`observed_order`: the shipped database (``_database``);
- :class:`JetSwitchCase`, :func:`run_jetswitch`, :func:`run_jetswitches`,
  :func:`jetswitch_study_tables`, :func:`jet_force`, :func:`separation_onset`: the slot
  jet switched on / off against the transient JI model (``_jetswitch``, ``_jetswitch_tables``);
- :func:`loo_study`, :func:`ci_table`: the slot-jet multi-fidelity comparison
  (``_multifidelity``); :func:`indicial_summary`: the Transient 1 summary.
- :class:`Body3DCase`, :func:`run_body3d`, :func:`body3d_cases`, :func:`body3d_study`,
  :func:`load_body3d`: the one 3-D case family, Euler of the baseline body of
  revolution at incidence on a half-domain O-grid against the panel model (``_body3d``).
"""

from fsji_cases.cfd._body3d import (
    Body3DCase,
    body3d_cases,
    body3d_study,
    load_body3d,
    rerun_body3d,
    run_body3d,
)
from fsji_cases.cfd._cases import (
    CaseResult,
    JetSlot,
    WallCase,
    read_surface,
    run_case,
    run_cases,
    write_case,
)
from fsji_cases.cfd._database import (
    build_tables,
    database_cases,
    load_shipped,
    observed_order,
    panel_axial_coefficient,
    run_database,
    save_tables,
)
from fsji_cases.cfd._foam import INSTALL_HINT, FoamNotFoundError, foam_available, foam_environment
from fsji_cases.cfd._indicial import (
    RMS_MIN_STATION,
    STARTUP_FRACTION,
    indicial_case,
    indicial_cases,
    indicial_summary,
    model_columns,
)
from fsji_cases.cfd._jetswitch import JetSwitchCase, run_jetswitch, run_jetswitches
from fsji_cases.cfd._jetswitch_tables import (
    jet_force,
    jetswitch_study_tables,
    separation_onset,
)
from fsji_cases.cfd._multifidelity import ci_table, loo_study
from fsji_cases.cfd._slotjet import P_INF_JET, model_profile, slot_jet_case
from fsji_cases.cfd._validation import (
    ogive_outline,
    panel_kernel_ratio,
    planar_profile_case,
    shock_expansion_2d,
    vehicle_axisymmetric_case,
)

__all__ = [
    "INSTALL_HINT",
    "P_INF_JET",
    "RMS_MIN_STATION",
    "STARTUP_FRACTION",
    "Body3DCase",
    "CaseResult",
    "FoamNotFoundError",
    "JetSlot",
    "JetSwitchCase",
    "WallCase",
    "body3d_cases",
    "body3d_study",
    "build_tables",
    "ci_table",
    "database_cases",
    "foam_available",
    "foam_environment",
    "indicial_case",
    "indicial_cases",
    "indicial_summary",
    "model_columns",
    "jet_force",
    "jetswitch_study_tables",
    "load_body3d",
    "load_shipped",
    "loo_study",
    "model_profile",
    "observed_order",
    "ogive_outline",
    "panel_axial_coefficient",
    "panel_kernel_ratio",
    "planar_profile_case",
    "read_surface",
    "rerun_body3d",
    "run_body3d",
    "run_case",
    "run_cases",
    "run_database",
    "run_jetswitch",
    "run_jetswitches",
    "save_tables",
    "separation_onset",
    "shock_expansion_2d",
    "slot_jet_case",
    "vehicle_axisymmetric_case",
    "write_case",
]
