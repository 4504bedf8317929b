# %% [markdown]
# # Reading a campaign's summary with pandas
#
# A campaign directory holds `summary.csv` and `summary.parquet`, one row per condition
# ({doc}`../campaigns`). Any tool reads them; here pandas. This page first makes a small
# campaign (a few seconds); point `DIR` at your own, e.g. the demo's `rodfall-demo`.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from rodfall.sweep import SUMMARY_COLUMNS, parse_spec, run_campaign

DIR = "grid-campaign"
spec = parse_spec({"sweep": {"l": [10, 30], "rho_l2": [1, 3, 10, 30], "realizations": 3,
                             "T": 10.0, "seed": 7}})
run_campaign(spec, DIR, workers=1)
print("columns:", ", ".join(SUMMARY_COLUMNS))

# %% [markdown]
# `plateau_speed` is `-<vbar_y>` over the untrapped realizations (`sqrt(gd)` units) with
# its standard error `plateau_speed_se`; `tau_rot` is NaN with a reason in
# `tau_rot_reason` where `C(t)` does not reach `1/e` in the lag window; `y_trap_mean` is
# defined only where at least three realizations trap. (`l = 10` at `rho l^2 = 30` has
# `rho d l = 3 > 1` and is cut, as in the paper: NaN in the table.)

# %%
summary = pd.read_parquet(f"{DIR}/summary.parquet")  # or pd.read_csv(f"{DIR}/summary.csv")
summary["v_over_sqrt_gl"] = summary["plateau_speed"] / np.sqrt(summary["l"])
table = summary.pivot(index="rho_l2", columns="l", values="plateau_speed")
print(table.round(3).to_string())
print(summary.groupby("l")["n_trapped"].sum().to_string())

# %%
fig, ax = plt.subplots(figsize=(4, 3), layout="constrained")
for l, rows in summary.groupby("l"):
    ax.errorbar(rows["rho_l2"], rows["plateau_speed"], rows["plateau_speed_se"],
                marker="o", capsize=2, label=f"l/d = {l:g}")
ax.set(xscale="log", xlabel=r"$\rho l^2$", ylabel=r"$-\langle\bar v_y\rangle/\sqrt{gd}$")
ax.legend()
fig.savefig("speed.png", dpi=80)
