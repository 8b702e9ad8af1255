"""
Co-Kriging on the Forrester problem
===================================

Eleven cheap samples and four expensive ones of Forrester's one-dimensional
benchmark, fused by co-Kriging with the three estimates of the scale factor
``rho``. The truth is ``rho = 2``: maximum likelihood and least squares find
it; the dissertation's fast rho (Eq. 2.35) is a cosine and cannot exceed 1.
"""

import matplotlib.pyplot as plt
import numpy as np

from romkit import CoKriging, Kriging


def f_e(x):
    """Expensive function."""
    return (6 * x - 2) ** 2 * np.sin(12 * x - 4)


def f_c(x):
    """Cheap function: a scaled and shifted copy."""
    return 0.5 * f_e(x) + 10 * (x - 0.5) - 5


Xc = np.linspace(0, 1, 11)[:, None]
Xe = np.array([[0.0], [0.4], [0.6], [1.0]])
x = np.linspace(0, 1, 201)[:, None]

fig, ax = plt.subplots(figsize=(6.5, 4), layout="constrained")
ax.plot(x, f_e(x[:, 0]), "k", lw=2, label="expensive truth")
ax.plot(x, f_c(x[:, 0]), color="0.6", label="cheap function")
for rho, style in (("mle", "-"), ("ls", "--"), ("fast", ":")):
    ck = CoKriging(rho=rho, poly_diff=0 if rho == "fast" else None)
    ck.fit(Xc, f_c(Xc[:, 0]), Xe, f_e(Xe[:, 0]))
    err = np.sqrt(np.mean((ck.predict(x).ravel() - f_e(x[:, 0])) ** 2))
    print(f"rho={rho!r}: rho_ = {ck.rho_:.3f}, RMSE on [0, 1] = {err:.3f}")
    ax.plot(x, ck.predict(x), style, label=f"co-Kriging, rho='{rho}' ({ck.rho_:.2f})")
alone = Kriging().fit(Xe, f_e(Xe[:, 0]))
ax.plot(x, alone.predict(x), color="tab:red", lw=0.8, label="Kriging of the 4 expensive samples")
ax.plot(Xe, f_e(Xe[:, 0]), "ko", label="expensive samples")
ax.set_xlabel("x (-)")
ax.set_ylabel("f(x) (-)")
ax.set_ylim(-12, 20)
ax.legend(fontsize=7, ncol=2)
plt.show()
