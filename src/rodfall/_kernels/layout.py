"""Layouts of the small arrays the kernels share, and the engine's tuning constants."""

# Layout of the parameter vector ``par``.
P_HALF_LENGTH, P_RADIUS, P_M, P_INERTIA, P_G, P_K, P_ETA, P_KT, P_ETAT, P_MU = range(10)
P_DT, P_MARGIN_FAR, P_MARGIN_NEAR, P_TRAP_SPEED2, P_SPEED_ARM, P_BOX = range(10, 16)
N_PAR = 16
# Layout of the float state ``fst``: position in a local frame whose origin, on the
# ORIGIN_GRID, is ``F_SHIFT*`` in unwrapped coordinates (so contacts use small numbers),
# velocities, the force at the step, the axis ``u``, the Kahan compensations, and the
# displacement bounds of the neighbour lists.
F_X, F_Y, F_TH, F_VX, F_VY, F_OM, F_FX, F_FY, F_TAU, F_SHIFTX, F_SHIFTY = range(11)
F_UX, F_UY, F_CX, F_CY, F_CTH, F_CVY, F_DISP_FAR, F_DISP_NEAR, F_STIFFNESS = range(11, 20)
N_FST = 20
# Layout of the integer state ``ist``.
I_STEP, I_TRAP_COUNT, I_NEXT_SAMPLE, I_STATUS, I_N_OVERLAP, I_N_HIST, I_GENTLE = range(7)
I_N_CON, I_N_TOUCH = 7, 8
N_IST = 9
# Layout of the counters ``stats``.
S_INTEGRATED, S_JUMPED, S_JUMPS, S_EPISODES, S_CONTACT_STEPS, S_FAR_BUILDS, S_NEAR_BUILDS = (
    range(7)
)
S_COARSE_STEPS, S_COARSE_COVERED = 7, 8
# velocity-Verlet steps at dt in contact / sustained (fast-mode) steps of a single dt
S_CONTACT_AT_DT, S_SUSTAINED_AT_DT = 9, 10
N_STATS = 11
#: Integration modes: step every dt; exact free-flight jumps; jumps plus coarse steps
#: through sustained contacts.
MODE_VERLET, MODE_EXACT, MODE_FAST = 0, 1, 2
#: Fast mode: contacts count as sustained once every overlapping obstacle has had a
#: normal velocity below GENTLE_SPEED (in sqrt(g d)) for GENTLE_STEPS consecutive steps:
#: an impact's compression passes through v_n = 0 far quicker than that, so impacts,
#: and any contact that starts faster, stay at dt ...
GENTLE_SPEED = 1e-3
GENTLE_STEPS = 300
#: ... and is then stepped with backward-Euler steps (frictionless contacts, see
#: :mod:`rodfall._kernels.implicit`) of at most IMPLICIT_MAX_STEPS dt, each moving no
#: point of the rod farther than FAST_MOVE * d, so the contact geometry changes little
#: within a step ...
IMPLICIT_MAX_STEPS = 1024
FAST_MOVE = 0.005
#: ... or, with friction, with velocity-Verlet steps of at most FAST_MAX_STEPS dt,
#: keeping omega_max * step <= FAST_OMEGA_STEP (velocity Verlet is stable below 2).
FAST_MAX_STEPS = 64
FAST_OMEGA_STEP = 1.0

#: Smallest jump worth planning, and the free-flight margin (in steps) that ends stepping.
K_MIN = 16
K_EXIT = 32
#: The axis is rotated incrementally each dt step and recomputed from theta after every
#: multi-dt step and every this many steps (a power of two), so both methods
#: resynchronise at the same steps.
AXIS_RESYNC = 4096
#: Spacing of the local origins (a power of two, so moving the origin is exact).
ORIGIN_GRID = 2.0**-20
#: Why :func:`integrate_steps` returned.
R_LIMIT, R_NEAR_LIST, R_FREE, R_STOP = range(4)
