"""CFD reference level: rhoCentralFoam (OpenFOAM) cases through foamlib."""

from fsji_cases.cfd._cases import (
    CaseResult,
    JetSlot,
    WallCase,
    read_surface,
    run_case,
    run_cases,
    write_case,
)
from fsji_cases.cfd._foam import FoamNotFoundError, foam_available, foam_environment
