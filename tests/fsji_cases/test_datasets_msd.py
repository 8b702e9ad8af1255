"""romkit.datasets.load_msd ships exactly the MSD study's maneuvers (without importing it)."""

import numpy as np

from fsji_cases.msd import MSDStudyConfig
from fsji_cases.studies import msd as study
from romkit.datasets import load_msd


def test_shipped_msd_maneuvers_equal_the_study_signals():
    config = MSDStudyConfig()
    for case in (0, 2):
        bench = load_msd(case)
        force = study.case_signals(config, case, "test", n=3)
        ref = study._reference(config, force)
        for i in range(3):
            np.testing.assert_allclose(
                bench.tests["test"].U[i][:, 0], force[i, ::2], rtol=1e-6, atol=1e-7
            )
            np.testing.assert_allclose(bench.tests["test"].Y[i][:, 0], ref[i], rtol=1e-6, atol=1e-9)
