"""
A stability boundary found by EDSD
==================================

Explicit design space decomposition (dissertation Sec. 2.4.2) places samples
where a support vector machine boundary between stable (0) and unstable (1)
is least certain. The labelling function stands in for a simulation followed
by a stability test (ARMA or DMD): here an analytic flutter-like boundary in a
two-parameter space, unstable at low stiffness and high dynamic pressure.
"""

import matplotlib.pyplot as plt
import numpy as np

from romkit.stability import EDSD


def label(X):
    """1 = unstable: below a curved stiffness limit that rises with dynamic pressure."""
    q, k = X[:, 0], X[:, 1]
    return (k < 0.2 + 0.5 * q**1.5).astype(int)


bounds = [[0.0, 1.0], [0.0, 1.0]]  # dynamic pressure (-), stiffness (-)
out = EDSD(bounds, max_samples=60, random_state=0).run(label)
print(f"{out.n_evaluations} evaluations, converged: {out.converged}")
check = np.random.default_rng(1).random((4000, 2))
errors = np.mean(out.boundary.predict(check) != label(check))
print(f"misclassified fraction of the square: {errors:.3f}")

# %%
# The samples cluster along the boundary; the black line is the SVM's zero
# contour, the dashed line the true boundary.

g = np.linspace(0, 1, 200)
Q, K = np.meshgrid(g, g)
dec = out.boundary.decision_function(np.column_stack([Q.ravel(), K.ravel()])).reshape(Q.shape)
fig, ax = plt.subplots(figsize=(5, 4.5), layout="constrained")
ax.contour(Q, K, dec, levels=[0.0], colors="k")
ax.plot(g, 0.2 + 0.5 * g**1.5, "--", color="0.5")
unstable = out.labels == 1
ax.scatter(*out.X[unstable].T, c="tab:red", s=16, label="unstable sample")
ax.scatter(*out.X[~unstable].T, c="tab:blue", s=16, label="stable sample")
ax.plot([], [], "k", label="SVM boundary")
ax.plot([], [], "--", color="0.5", label="true boundary")
ax.set_xlabel("dynamic pressure (normalized, -)")
ax.set_ylabel("stiffness (normalized, -)")
ax.set_title(f"EDSD: {out.n_evaluations} simulations")
ax.legend(fontsize=8, loc="upper left")
plt.show()
