"""The rom study's dynamic-model ranking, with NARX beside the dissertation's models."""

import numpy as np
import pandas as pd

from fsji_cases.studies.rom.verification import VERIFY_MODELS, model_ranking


def test_narx_is_ranked_with_the_others_and_a_divergent_run_counts_as_infinite():
    errors = pd.DataFrame(
        {
            "case": ["a", "b", "c"],
            "re_steady_pct": [50.0, 60.0, 70.0],
            "re_linear_pct": [1.0, 2.0, 150.0],
            "re_unsteady_pct": [40.0, 45.0, 50.0],
            "re_ed_pct": [9.0, 8.0, 3.0],
            "re_edc_pct": [12.0, 14.0, 13.0],
            # NARX best on two cases, its free run diverged on the third
            "re_narx_pct": [0.5, 1.5, np.inf],
        }
    )
    assert "narx" in VERIFY_MODELS
    r = model_ranking(errors).set_index("model")
    narx = r.loc["NARX (output feedback, romkit defaults)"]
    assert narx["rank"] == 1 and narx["median_re_pct"] == 1.5
    assert np.isinf(narx["max_re_pct"]) and narx["best_in_cases"] == 2
    assert r.loc["ED (Eq. 2.10)", "best_in_cases"] == 1
    assert list(r["rank"]) == list(range(1, 7))
    assert r["median_re_pct"].is_monotonic_increasing
    # without the NARX column (cached pieces of an older run) the others are unchanged
    old = model_ranking(errors.drop(columns="re_narx_pct")).set_index("model")
    assert len(old) == 5
    assert old.loc["ED (Eq. 2.10)", "median_re_pct"] == r.loc["ED (Eq. 2.10)", "median_re_pct"]
