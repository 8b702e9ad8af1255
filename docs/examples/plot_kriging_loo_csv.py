"""
Kriging with leave-one-out on a CSV file
========================================

Fit a universal Kriging model to a table read from a CSV file and judge it by
closed-form leave-one-out (LOO) before trusting it. The first block writes a
small CSV so that the example runs anywhere; point ``path`` at your own file
and name its input and output columns instead.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from romkit import Kriging
from romkit.sampling import latin_hypercube

# %%
# The data: a CSV with two inputs and one output (replace by your file)
# ---------------------------------------------------------------------
# Here, the lift coefficient of a made-up wing over angle of attack (deg) and
# Mach number, sampled by a maximin Latin hypercube.

X = latin_hypercube(30, [[0.0, 10.0], [1.5, 4.0]], optimization="maximin", random_state=1)
cl = 0.08 * X[:, 0] / np.sqrt(X[:, 1] ** 2 - 1) + 0.002 * X[:, 0] ** 2
path = Path(tempfile.mkdtemp()) / "wing.csv"
pd.DataFrame({"alpha_deg": X[:, 0], "mach": X[:, 1], "CL": cl}).to_csv(path, index=False)

table = pd.read_csv(path)
inputs, output = ["alpha_deg", "mach"], "CL"
X, y = table[inputs].to_numpy(), table[output].to_numpy()

# %%
# Fit and validate
# ----------------
# ``poly=1`` is a linear trend; ``loo_predict`` gives every sample's prediction
# by the model fitted to all others (correlation parameters held at the fit).

model = Kriging(poly=1, corr="gauss").fit(X, y)
loo = model.loo_predict()
rmse = float(np.sqrt(np.mean((loo - y) ** 2)))
print("correlation parameters theta_ (per input, normalized units):", model.theta_)
print(f"LOO RMSE of CL: {rmse:.2e} (output range {np.ptp(y):.2f})")

# %%
# Draw the LOO predictions against the data: points on the diagonal are
# predicted well without having been seen.

fig, ax = plt.subplots(figsize=(4.5, 4.2), layout="constrained")
ax.plot(y, loo, "o", ms=5)
lims = [y.min(), y.max()]
ax.plot(lims, lims, "k--", lw=0.8, label="perfect prediction")
ax.set_xlabel("$C_L$ in the CSV (-)")
ax.set_ylabel("$C_L$ predicted by leave-one-out (-)")
ax.set_title(f"Kriging, {len(y)} samples: LOO RMSE {rmse:.1e}")
ax.legend()
plt.show()
