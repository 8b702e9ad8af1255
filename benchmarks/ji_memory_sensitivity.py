"""How the Ch. 5 / Sec. 8.2 rows depend on the jet-interaction memory constant.

Not a timing benchmark: an analysis script kept beside them because it runs a study
several times side by side. It reruns the step cases of the sensitivity study
(Tables 5.3 / 8.2 steps) and its jet pulses (Sec. 5.4, Figs. 5.20-5.21: k = 0.01, 0.1,
1) with ``TransientJI(upstream_time_factor=f)`` for several ``f`` and prints the
Table 5.4, 5.5 and 8.2 rows and the jet-pulse rows (RE against the quasi-steady
model, peak ratio, rise time) per ``f``, so a reader sees which conclusions depend
on the constant. ``f = 2`` is the default (the dissertation's Fig.
5.22: the separation region forms within about T/8 at k = 1); the shipped 2-D laminar
slot-jet CFD (Transient 2) fits ``f`` = 10-13.

Run:  python benchmarks/ji_memory_sensitivity.py [--factors 2 5 12] [--full] --out DIR
Writes ``ji_memory_sensitivity.csv`` in DIR.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import pandas as pd


def main():
    from fsji_cases.studies import sensitivity as sens
    from fsji_cases.studies._resume import PieceStore

    ap = argparse.ArgumentParser()
    ap.add_argument("--factors", type=float, nargs="+", default=[2.0, 5.0, 12.0])
    ap.add_argument("--full", action="store_true", help="the study's full settings")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for f in a.factors:
        st = dataclasses.replace(sens.settings(not a.full), upstream_time_factor=float(f))
        with tempfile.TemporaryDirectory() as tmp:
            store = PieceStore(Path(tmp), {"settings": dataclasses.asdict(st)})
            res = sens._run_cases(
                sens._ch5_cases() + sens._ch8_cases(), st, store, None, f"steps, f = {f:g}"
            )
            # the jet pulses of Sec. 5.4 / Figs. 5.20-5.21 (the only periodic input
            # that passes through the jet-interaction memory)
            jets = [s for s in sens._frequency_cases() if s["what"] == "jet"]
            fres = sens._run_cases(jets, st, store, None, f"jet pulses, f = {f:g}")
        for name, table in (
            ("table_5_4", sens.table_5_4(res)),
            ("table_5_5", sens.table_5_5(res)),
            ("table_8_2", sens.table_8_2(res)),
            ("jet_pulses", sens.frequency_summary(jets, fres)),
        ):
            rows.append(table.assign(table=name, upstream_time_factor=f))
    out = pd.concat(rows, ignore_index=True)
    path = a.out / "ji_memory_sensitivity.csv"
    out.to_csv(path, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(out.to_string(index=False))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
