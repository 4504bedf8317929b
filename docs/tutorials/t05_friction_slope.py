# %% [markdown]
# # Friction on a slope
#
# With `mu > 0` every contact also carries a Cundall-Strack tangential spring-dashpot
# (`k_t = 2k/7`, `eta_t = 2 eta/7`) capped by Coulomb's `|F_t| <= mu F_n`
# ({doc}`../model`). A rod resting across two obstacles below it, its axis tilted by
# `alpha`, is a block on an incline: it slides at `a = g (sin alpha - mu cos alpha)` when
# `mu < tan alpha` and sticks otherwise (the scene of `tests/engine/test_friction.py`).

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

import rodfall


def on_slope(alpha, mu, T=1.0, method="exact"):
    """Rod across two obstacles at s = -7.5 and 7.5, just below its axis."""
    p = rodfall.Params(l=30.0, rho_l2=0.01, mu=mu)
    x = y = 0.5 * p.box
    below = -(0.5 * p.d + 1e-7)  # touching, 1e-7 from overlap
    u, n = np.array([math.cos(alpha), math.sin(alpha)]), np.array([-math.sin(alpha),
                                                                    math.cos(alpha)])
    xy = np.array([[x, y] + s * u + below * n for s in (-7.5, 7.5)])
    traj = rodfall.simulate(p, obstacles=xy, state=rodfall.State(x, y, alpha, 0, 0, 0),
                            T=T, sample_dt=1e-3, method=method)
    down_slope = -(traj.vx * u[0] + traj.vy * u[1])
    return p, traj, down_slope


# %% [markdown]
# At `alpha = 30°` (`tan alpha = 0.577`) for three friction coefficients, the velocity
# down the slope grows linearly after a short landing transient; its slope is the
# acceleration.

# %%
alpha = math.radians(30)
fig, ax = plt.subplots(figsize=(4.5, 3), layout="constrained")
for mu in (0.0, 0.1, 0.3):
    p, traj, v = on_slope(alpha, mu)
    late = traj.t > 0.05
    measured = np.polyfit(traj.t[late], v[late], 1)[0]
    expected = p.g * (math.sin(alpha) - mu * math.cos(alpha))
    print(f"mu = {mu}: a = {measured:.4f} g, g (sin - mu cos) = {expected:.4f} g")
    ax.plot(traj.t, v, label=f"mu = {mu}")
ax.set(xlabel="t", ylabel="velocity down the slope", title="alpha = 30°")
ax.legend()
fig.savefig("slope.png", dpi=80)

# %% [markdown]
# At `alpha = 20°` (`tan alpha = 0.364`) with `mu = 0.5` the rod sticks: the paper's
# trapping rule (speed below `1e-5` for 0.5 time units) stops the run. The fast method
# (backward-Euler steps of up to 4096 dt through sustained contacts, with the
# Cundall-Strack friction solved within each step) gives the same outcome in far fewer
# steps.

# %%
for method in ("exact", "fast"):
    _, traj, v = on_slope(math.radians(20), mu=0.5, T=1.0, method=method)
    print(f"{method}: trapped {traj.trapped} at t = {traj.t_trap:.3f}, "
          f"max |v| after landing {np.max(np.abs(v[traj.t > 0.02])):.1e}, "
          f"steps integrated {traj.stats['steps_integrated']}")
