# %% [markdown]
# # One run: trajectory and orientational correlation
#
# Simulate one rod with the paper's random start, look at its path and its descent
# speed, and measure the head-tail-symmetric orientational correlation
# `C(t) = <cos 2[theta(t0 + t) - theta(t0)]>` with {mod}`rodfall.analysis.rotation`.
# The settings are small (a few time units) so that the page runs in seconds; the
# paper's runs last `T = 5000`.

# %%
import matplotlib.pyplot as plt
import numpy as np

import rodfall
from rodfall.analysis import cumulative_descent_speed, orientation_correlation, tau_rot

p = rodfall.Params(l=30.0, rho_l2=5.0)  # the paper's defaults for everything else
traj = rodfall.simulate(p, seed=7, T=20.0, sample_dt=0.01)
print(f"{len(traj)} samples, {p.n_obstacles} obstacles in a box of side {p.box:g}")
print(f"fell {traj.fall_distance:.2f} d in T = {traj.t[-1]:g}; trapped: {traj.trapped}")
print(f"contact steps {traj.stats['contact_steps']}, jumped {traj.stats['steps_jumped']}")

# %% [markdown]
# `x, y, theta` are unwrapped (continuous across the periodic box); `traj.stats` counts
# what the engine did. The cumulative descent speed is `vbar_y(t) = (y(t) - y(0)) / t`
# ({func}`rodfall.analysis.cumulative_descent_speed`).

# %%
vbar = cumulative_descent_speed(traj.t, traj.y)
fig, (ax_xy, ax_v) = plt.subplots(1, 2, figsize=(8, 3.2), layout="constrained")
ax_xy.plot(traj.x - traj.x[0], traj.y - traj.y[0])
ax_xy.set(xlabel="x / d", ylabel="y / d", title="centre of mass")
ax_v.plot(traj.t[1:], -vbar[1:])
ax_v.set(xlabel="t", ylabel=r"$-\bar v_y / \sqrt{gd}$", title="cumulative descent speed")
fig.savefig("trajectory.png", dpi=80)
print(f"-vbar_y(T) = {-vbar[-1]:.3f} sqrt(gd)")

# %% [markdown]
# `C(t)` averages over every time origin of the run, summed directly at log-spaced lags;
# {func}`rodfall.analysis.tau_rot` finds where it reaches `1/e` (NaN,
# with the reason, when it does not within the lag window).

# %%
lags, C = orientation_correlation(traj.theta, traj.sample_dt, max_lag=10.0)
tau = tau_rot(lags, C)
fig, ax = plt.subplots(figsize=(4, 3), layout="constrained")
ax.semilogx(lags, C, marker=".")
ax.axhline(np.exp(-1), color="0.6", lw=0.8)
ax.set(xlabel="lag t", ylabel="C(t)")
fig.savefig("correlation.png", dpi=80)
print(f"C at the largest lag {lags[-1]:g}: {C[-1]:.3f}; tau_rot = {tau.tau:.3f} {tau.reason}")
