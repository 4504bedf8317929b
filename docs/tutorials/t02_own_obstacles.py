# %% [markdown]
# # Your own obstacles and initial state
#
# {func}`rodfall.simulate` takes any obstacle positions, an `(N, 2)` array in the periodic
# box `[0, L)^2` with `L = params.box` (`box_factor * l`), and any initial
# {class}`rodfall.State` `(x, y, theta, vx, vy, omega)` that does not overlap an obstacle.
# `rho_l2` is still required by {class}`rodfall.Params` but only sets the random field,
# which is not drawn here. Two scenes: a square lattice and a cluster.

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

import rodfall

p = rodfall.Params(l=10.0, rho_l2=1.0, box_factor=21.0)  # box L = 210
L = p.box
print(f"box side L = {L:g}, rod l = {p.l:g}, d = {p.d:g}")

# %% [markdown]
# ## A square lattice
#
# Obstacles every `a = 14` (the rod, `l + d = 11` long, fits between two of them; `L / a`
# is a whole number, so the lattice is periodic). The rod
# starts between four obstacles, tilted, with a sideways push.

# %%
a = 14.0
grid = np.arange(a / 2, L, a)
lattice = np.array([(x, y) for x in grid for y in grid])
c = L / 2 + a / 2  # the middle of a lattice cell
start = rodfall.State(x=c, y=c, theta=math.radians(60), vx=0.4, vy=0.0, omega=0.05)
traj = rodfall.simulate(p, obstacles=lattice, state=start, T=30.0, sample_dt=0.01)
print(f"{len(lattice)} obstacles; fell {traj.fall_distance:.1f} d in {traj.t[-1]:g}, "
      f"{traj.stats['contact_episodes']} contact episodes, trapped: {traj.trapped}")

# %%
def draw(ax, traj, xy, title):
    """The rod's path, the rod every 2 time units, and the obstacles near the path."""
    x0, y0 = traj.x[0], traj.y[0]
    # unwrapped positions: shift the obstacles by whole boxes next to the path
    x_min, x_max = traj.x.min() - 8, traj.x.max() + 8
    y_min, y_max = traj.y.min() - 8, traj.y.max() + 8
    for sx in np.arange(np.floor(x_min / L), np.ceil(x_max / L) + 1) * L:
        for sy in np.arange(np.floor(y_min / L), np.ceil(y_max / L) + 1) * L:
            px, py = xy[:, 0] + sx, xy[:, 1] + sy
            near = (px > x_min) & (px < x_max) & (py > y_min) & (py < y_max)
            ax.plot(px[near] - x0, py[near] - y0, "k.", ms=3)
    ax.plot(traj.x - x0, traj.y - y0, lw=0.8)
    for i in range(0, len(traj), 200):
        u = 0.5 * p.l * np.array([np.cos(traj.theta[i]), np.sin(traj.theta[i])])
        c = np.array([traj.x[i] - x0, traj.y[i] - y0])
        ax.plot(*np.transpose([c - u, c + u]), color="C1", lw=2, alpha=0.6)
    ax.set(aspect="equal", xlabel="x / d", ylabel="y / d", title=title)


fig, ax = plt.subplots(figsize=(4, 5), layout="constrained")
draw(ax, traj, lattice, "square lattice")
fig.savefig("lattice.png", dpi=80)

# %% [markdown]
# ## A cluster
#
# A disc of 500 random obstacles (radius 40, `rho l^2` about 10) 40 below the rod;
# elsewhere the box is empty. The rod falls freely (the engine jumps that stretch
# analytically), lands on the cluster and works its way through it, or comes to rest.

# %%
rng = np.random.default_rng(3)
r = 40.0 * np.sqrt(rng.uniform(size=500))
phi = rng.uniform(0, 2 * np.pi, size=500)
cluster = np.column_stack([L / 2 + r * np.cos(phi), L / 2 - 80.0 + r * np.sin(phi)])
start = rodfall.State(x=L / 2, y=L / 2, theta=0.2, vx=0.0, vy=0.0, omega=0.0)
traj = rodfall.simulate(p, obstacles=cluster, state=start, T=40.0, sample_dt=0.01)
free_fall = traj.y[0] - 0.5 * p.g * traj.t**2
first = traj.t[np.argmax(np.abs(traj.y - free_fall) > 1e-9)]  # leaves the free-fall parabola
print(f"first contact at t = {first:.2f} (a fall of {0.5 * p.g * first**2:.1f} d); "
      f"fell {traj.fall_distance:.1f} d, trapped: {traj.trapped}")
print(f"steps integrated {traj.stats['steps_integrated']}, jumped {traj.stats['steps_jumped']}")

fig, ax = plt.subplots(figsize=(4, 5), layout="constrained")
draw(ax, traj, cluster, "cluster")
fig.savefig("cluster.png", dpi=80)
