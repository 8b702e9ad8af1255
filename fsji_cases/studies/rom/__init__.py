"""The FSJI reduced-order model across the flight envelope (dissertation Sec. 6.1-6.2).

Trained on an engineering-level stand-in for FUN3D
-----------------------------------------------------
The dissertation trains its ROM on FUN3D RANS solutions. Here the
"high-fidelity" level is the engineering-level loads model of
:mod:`fsji_cases.vehicle` (shock-expansion panels + piston theory + the
semi-empirical jet interaction; see :func:`steady_truth`), so every number this
study writes is a property of the method on that stand-in, not a CFD number.
The ``source`` column of each table says so.

Steps (one section per dissertation step)
-----------------------------------------
1. Steady model (Sec. 6.1, 6.2.1): Latin hypercube of the Table 6.1
   parameters mapped to the Table 6.2 inputs with the Fig. 6.1 clustering
   (:func:`fsji_cases.envelope.fsji_clustered_sample`); the truth's pressure
   coefficient field ``Cp = (p - p_inf)/q`` and its load coefficients
   (C_X ... C_MZ, generalized force) at each sample. Candidates, all scored by
   closed-form leave-one-out (:func:`romkit.validation.leave_one_out`):

   * field: :class:`romkit.PODSurrogate` with ``r`` POD modes and either one
     Kriging for all modal amplitudes (shared theta) or one per mode
     (:class:`fsji_cases.loads_rom.PerOutputKriging`); the mode count and the
     strategy with the lowest LOO median p/q MAE are kept;
   * loads: integrated from the selected field model, or Kriged directly
     (shared or per output); per load the lower LOO median wins.

   Table 6.4 (``table_6_4_steady_loo.csv``): LOO median and 95 % bootstrap CI
   (100 x n resamples) of the p/q MAE and of the load relative errors, plus a
   *scaled* error ``|dC| / rms(C)`` (rms over the design) that stays
   meaningful for loads whose value at a point can be near zero (C_MX of an
   axisymmetric body; Sec. 6.2.1). Errors for n = 100, 300, 1030.
   ``MAE of p/q`` equals the MAE of Cp: the two differ by ``p_inf/q = 2/(gamma
   M^2)``, a known function of the input Mach number.

Fig. 6.9 (e)-(f) (:func:`run_coupled`): the 10 Hz flexible vehicle flown by
:class:`~fsji_cases.vehicle.flight.FlightSimulator` after the Table 6.9 jet step,
the loads of every step from the truth, the linear ROM or the NCF ROM
(:func:`coupled_jet_step`); L2 relative errors of tip deflection, first-mode
amplitude and normal acceleration in ``coupled_jet_step_errors.csv``, the
"jet step misidentified" claim in ``claims_fig_6_9.csv``.

Tables (CSV) are written to ``out_dir`` and drawn by ``paper_figures.rom``;
pieces (LOO results per design size, the fitted steady model, step responses per
condition, verification signals) are cached in ``out_dir/cache/rom-*`` so that
a rerun resumes.

Package layout (one module per step): :mod:`~fsji_cases.studies.rom.config`
(settings, the shared Kriging and piece stores), :mod:`~fsji_cases.studies.rom.truth`
(the engineering-level truth), :mod:`~fsji_cases.studies.rom.steady` (Sec. 6.1 /
6.2.1), :mod:`~fsji_cases.studies.rom.steps` (Sec. 6.2.2),
:mod:`~fsji_cases.studies.rom.verification` (Sec. 6.2.3) and
:mod:`~fsji_cases.studies.rom.coupled` (Fig. 6.9 (e)-(f)).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from fsji_cases.studies.rom.config import SOURCE_NOTE, Settings, settings
from fsji_cases.studies.rom.coupled import (
    COUPLED_F1_HZ,
    COUPLED_MODELS,
    COUPLED_RESPONSES,
    JET_STEP_MPA,
    TRUTH_WINDOW,
    coupled_errors,
    coupled_jet_step,
    jet_step_claim,
    run_coupled,
)
from fsji_cases.studies.rom.steady import (
    LOG_OFFSET,
    MODE_GROUPS,
    TABLE_6_4_DISSERTATION,
    TABLE_6_5,
    design,
    field_candidates,
    final_model,
    from_log_pq,
    load_candidates,
    load_errors,
    pq_offset,
    run_steady,
    steady_piece,
    table_6_4,
    to_log_pq,
    truncate_separate,
)
from fsji_cases.studies.rom.steps import (
    STEP_INPUTS,
    condition_design,
    kernel_loo_errors,
    run_steps,
)
from fsji_cases.studies.rom.truth import JETS, SteadyTruth, steady_truth
from fsji_cases.studies.rom.verification import (
    MEAN_CONDITION,
    SWEEP_AMPLITUDES,
    TABLE_6_7_DISSERTATION,
    VERIFY_MODELS,
    VERIFY_OUTPUTS,
    fig_6_9_claims,
    model_ranking,
    random_maneuvers,
    run_effective_dynamics,
    run_verification,
    table_6_7,
    verification_errors,
    verification_inputs,
)

__all__ = [
    "CAPTIONS",
    "COUPLED_F1_HZ",
    "COUPLED_MODELS",
    "COUPLED_RESPONSES",
    "DESCRIPTION",
    "JETS",
    "JET_STEP_MPA",
    "LOG_OFFSET",
    "MEAN_CONDITION",
    "MODE_GROUPS",
    "RUN_TIME",
    "SOURCE",
    "SOURCE_NOTE",
    "STEP_INPUTS",
    "SWEEP_AMPLITUDES",
    "Settings",
    "SteadyTruth",
    "TABLE_6_4_DISSERTATION",
    "TABLE_6_5",
    "TABLE_6_7_DISSERTATION",
    "TRUTH_WINDOW",
    "VERIFY_MODELS",
    "VERIFY_OUTPUTS",
    "condition_design",
    "coupled_errors",
    "coupled_jet_step",
    "design",
    "field_candidates",
    "fig_6_9_claims",
    "final_model",
    "from_log_pq",
    "jet_step_claim",
    "kernel_loo_errors",
    "load_candidates",
    "load_errors",
    "model_ranking",
    "pq_offset",
    "random_maneuvers",
    "run",
    "run_coupled",
    "run_effective_dynamics",
    "run_steady",
    "run_steps",
    "run_verification",
    "settings",
    "steady_piece",
    "steady_truth",
    "table_6_4",
    "table_6_7",
    "to_log_pq",
    "truncate_separate",
    "verification_errors",
    "verification_inputs",
]

DESCRIPTION = (
    "FSJI steady + unsteady loads ROM across the flight envelope (Sec. 6.1-6.2, Tables 6.4, "
    "6.6, 6.7); trained on an engineering-level stand-in for FUN3D"
)

SOURCE = (
    "engineering-level stand-in for CFD (FUN3D RANS): AeroModel3D steady loads and "
    "UnsteadyLoads (local indicial aerodynamics, transient jet interaction)"
)
RUN_TIME = ("~1 min (5 min at load 11)", "~15 min at load 11 (5 min of it the coupled flight)")
CAPTIONS = {
    "fig_6_1_inputs.png": "Fig. 6.1 analogue: the clustered LHS design in the Table 6.2 inputs",
    "fig_6_2_pressure.png": "Fig. 6.2 analogue: truth vs leave-one-out ROM pressure at the "
    "sample nearest to Table 6.5",
    "fig_6_3_steps.png": "Fig. 6.3 analogue: step responses at the sampled flight conditions "
    "and a leave-one-out Kriged one",
    "fig_6_9_verification_chirps.png": "Fig. 6.9 (a)-(d) analogue: truth, steady-only ROM and "
    "NCF ROM for the pitch and bending chirps",
    "fig_6_*_verification.png": "Figs. 6.4-6.8 analogues: truth, steady-only ROM and NCF ROM "
    "for pitch and bending motion (6.4-6.6) and jet pulses (6.7-6.8) at one reduced frequency",
    "fig_steady_error_vs_n.png": "steady ROM LOO error (median, 95 % CI) vs number of samples",
    "table_6_4_steady_loo.csv": "Table 6.4: LOO median and bootstrap CI of p/q MAE and load "
    "errors (relative and rms-scaled), per design size",
    "table_6_6_step_loo.csv": "Table 6.6: LOO L2 relative error of the Kriged step responses",
    "table_6_7_verification.csv": "Table 6.7: RE of the NCF, linear and steady-only models per "
    "input and reduced frequency",
    "steady_*_selection.csv": "LOO model selection: field transform, POD modes, multi-output "
    "strategy; integrated vs direct per load",
    "steady_loo_errors.csv": "LOO errors per sample and design size",
    "design_inputs.csv": "the Table 6.2 inputs of the largest design",
    "pressure_map.csv": "the Fig. 6.2 pressure fields",
    "truth_failures.csv": "design points where the truth raised (outside its validity range)",
    "step_*.csv": "step responses (Fig. 6.3) and their LOO errors",
    "verification_*.csv": "verification signals and their errors",
    "fig_6_9ef_coupled_jet_step.png": "Fig. 6.9 (e)-(f) analogue: the 10 Hz vehicle after the "
    "Table 6.9 jet step, flown with truth, linear and NCF loads (coupled)",
    "claims_fig_6_9.csv": "the Fig. 6.9 claims of Sec. 6.2.3, checked on the chirp maneuvers "
    "and the coupled jet step",
    "coupled_jet_step_signals.csv": "Fig. 6.9 (e)-(f) flights: jet, tip deflection, modal "
    "amplitude, normal acceleration and the loads, per model",
    "coupled_jet_step_errors.csv": "L2 relative error of the linear and NCF coupled responses "
    "against the truth's",
    "model_ranking.csv": "steady-only, linear, NCF, ED, EDC and NARX models ranked by their "
    "median RE over the verification cases (ED/EDC/NARX: beyond the dissertation)",
}


def run(out_dir: Path, *, quick: bool = False, executor=None) -> dict[str, pd.DataFrame]:
    """Run the ROM study; write the CSV tables into ``out_dir`` (figures: ``paper_figures.rom``).

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (created); pieces are cached in ``out_dir/cache/rom-*``.
    quick : bool, default False
        Smaller designs and grids (same code path).
    executor : concurrent.futures.Executor, optional
        Runs the design sizes (and the step-response simulations) in parallel.

    Returns
    -------
    dict of str to pandas.DataFrame
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    s = settings(quick)
    tables, steady_model = run_steady(out_dir, s, executor)
    step_tables, ks = run_steps(out_dir, s, executor)
    tables.update(step_tables)
    ed = run_effective_dynamics(out_dir, s, executor)
    tables.update(run_verification(out_dir, s, ks, steady_model, executor, ed))
    tables.update(run_coupled(out_dir, s, ks, steady_model, executor, tables.get("claims_fig_6_9")))
    return tables
