"""Analysis of rod trajectories: pure functions on numpy arrays (no engine, no files).

Modules, one per observable of the paper:

- :mod:`.drift`: cumulative descent speed ``vbar_y``, its ensemble averages, plateau speed;
- :mod:`.rotation`: orientational correlation ``C(t)`` and ``tau_rot``;
- :mod:`.diffusion`: mean-square displacements, ``D_cm``, ``D_rot``, velocity
  autocorrelation and non-Gaussian parameter (the needle-gas limit, ``g = 0``);
- :mod:`.trapping`: survival against trapping and the mean trapping distance;
- :mod:`.scaling`: log-log slopes (fitted and local) and the scaled variables of the
  collapses;
- :mod:`.records`: per-run records and the per-condition summary row;
- :mod:`.fits`: weighted power-law fits on a summary table, the upturn of the speed;
- :mod:`.slopes`: local slopes of a summary column per ``l/d``;
- :mod:`.stationarity`: whether a condition's speed still changes from ``T/2`` to ``T``;
- :mod:`.claims`: the paper's claims measured on a summary table, with standard errors.
"""

from .claims import Claim, friction_claims, paper_claims
from .diffusion import (
    EnsembleDiffusion,
    diffusion_coefficient,
    ensemble_diffusion,
    frame_square_displacement,
    mean_square_displacement,
    non_gaussian_parameter,
    rotational_square_displacement,
    thermal_speed,
    velocity_autocorrelation,
)
from .drift import (
    EnsembleDescentSpeed,
    PlateauSpeed,
    cumulative_descent_speed,
    ensemble_descent_speed,
    plateau_from_vbar,
    plateau_speed,
    required_untrapped,
)
from .fits import LogLogFit, Upturn, loglog_fit, upturn
from .records import (
    RECORD_KEYS,
    SUMMARY_KEYS,
    coarse_indices,
    condition_descent_speed,
    run_record,
    summarize_condition,
)
from .rotation import (
    EnsembleCorrelation,
    TauRot,
    ensemble_orientation_correlation,
    lag_indices,
    lag_window,
    orientation_correlation,
    tau_rot,
)
from .scaling import (
    PAPER_SLOPES,
    LocalSlopes,
    SlopeFit,
    local_slopes,
    power_law_slope,
    rho_d2,
    rho_d13_l53,
    rho_l2,
    scaled_fall_distance,
    scaled_speed_dense,
    scaled_speed_dilute,
    scaled_tau_rot,
    scaled_tau_rot_d,
    scaled_trap_distance,
)
from .slopes import LOCAL_SLOPE_COLUMNS, local_slope_table
from .stationarity import (
    STATIONARY_Z,
    Stationarity,
    condition_stationarity,
    speed_stationarity,
    stationarity_table,
)
from .trapping import MIN_TRAPS, SurvivalCurve, TrapMean, mean_trap_distance, trap_survival

__all__ = [
    "LOCAL_SLOPE_COLUMNS",
    "MIN_TRAPS",
    "PAPER_SLOPES",
    "RECORD_KEYS",
    "STATIONARY_Z",
    "SUMMARY_KEYS",
    "Claim",
    "EnsembleCorrelation",
    "EnsembleDescentSpeed",
    "EnsembleDiffusion",
    "LocalSlopes",
    "LogLogFit",
    "PlateauSpeed",
    "SlopeFit",
    "Stationarity",
    "SurvivalCurve",
    "TauRot",
    "TrapMean",
    "Upturn",
    "coarse_indices",
    "condition_descent_speed",
    "condition_stationarity",
    "cumulative_descent_speed",
    "diffusion_coefficient",
    "ensemble_descent_speed",
    "ensemble_diffusion",
    "ensemble_orientation_correlation",
    "frame_square_displacement",
    "friction_claims",
    "lag_indices",
    "lag_window",
    "local_slope_table",
    "local_slopes",
    "loglog_fit",
    "mean_square_displacement",
    "mean_trap_distance",
    "non_gaussian_parameter",
    "orientation_correlation",
    "paper_claims",
    "plateau_from_vbar",
    "plateau_speed",
    "power_law_slope",
    "required_untrapped",
    "rho_d2",
    "rho_d13_l53",
    "rho_l2",
    "rotational_square_displacement",
    "run_record",
    "scaled_fall_distance",
    "scaled_speed_dense",
    "scaled_speed_dilute",
    "scaled_tau_rot",
    "scaled_tau_rot_d",
    "scaled_trap_distance",
    "speed_stationarity",
    "stationarity_table",
    "summarize_condition",
    "tau_rot",
    "thermal_speed",
    "trap_survival",
    "upturn",
    "velocity_autocorrelation",
]
