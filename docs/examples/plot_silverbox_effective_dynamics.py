"""
Effective dynamics on measured data: Silverbox
==============================================

The Silverbox is an electronic circuit that behaves as a forced Duffing
oscillator; its input and output voltages were measured at 610 Hz (shipped
with romkit, ``romkit.datasets.load_silverbox``). A first-order effective
dynamics model (dissertation Eq. 2.10-2.19) is identified from the training
part of the record cut into overlapping maneuvers, then run free on the
multisine test, and its error is compared with the published scores that come
with the data set. ``benchmarks/bench_silverbox.py`` adds the second-order
model and a linear ARX fitted in the same run.
"""

import matplotlib.pyplot as plt
import numpy as np

from romkit.datasets import load_silverbox
from romkit.dynamics import EffectiveDynamics, segment_record

bench = load_silverbox()
u, y = bench.train.U[0], bench.train.Y[0]  # (n_steps, 1) each, volts
print(f"training record: {len(u)} samples at dt = {bench.dt * 1e3:.4f} ms")

# %%
# Identify: 256-sample maneuvers every 64 samples; the first 128 samples of each
# depend on inputs before the cut and, with the unobserved ringdown, are imputed
# (``tail="fit"``).

seg = segment_record(u, y, length=256, hop=64, warmup=128)
ed = EffectiveDynamics(
    order=1, tail="fit", warmup=seg.warmup, n_iter=5, ridge=1e-3, dt=bench.dt
).fit(seg.U, seg.Y)
print(f"{ed.n_maneuvers_} maneuvers")

# %%
# Free run on the multisine test, scored as the data set prescribes (RMSE in
# mV, skipping the first ``bench.skip`` samples).

test = bench.tests["multisine"]
y_hat = ed.predict(test.U[0])
rmse = bench.score(y_hat, "multisine")
print(f"ED free-run RMSE, multisine test: {rmse:.2f} {bench.unit}")
for model, scores in bench.published.items():
    if "multisine" in scores:
        print(f"  published, {model}: {scores['multisine']:.2f} {bench.unit}")

t = bench.dt * np.arange(len(y_hat))
window = slice(2000, 2300)
fig, axes = plt.subplots(2, 1, figsize=(7, 4.6), sharex=True, layout="constrained")
axes[0].plot(t[window], 1e3 * test.Y[0][window, 0], "k", lw=1.5, label="measured")
axes[0].plot(t[window], 1e3 * y_hat[window, 0], "tab:orange", lw=1, label="effective dynamics")
axes[0].set_ylabel("output voltage (mV)")
axes[0].set_ylim(-220, 260)  # room for the legend above the signal
axes[0].legend(fontsize=8, ncol=2, loc="upper left")
axes[1].plot(t[window], 1e3 * (y_hat - test.Y[0])[window, 0], "tab:red", lw=1)
axes[1].set_ylabel("error (mV)")
axes[1].set_xlabel("time (s)")
for ax in axes:
    ax.grid(alpha=0.3)
axes[0].set_title(f"Silverbox multisine test, free run: RMSE {rmse:.2f} mV over the whole test")
plt.show()
