# %% [markdown]
# # A small campaign: summary and a figure
#
# A campaign is a grid of conditions `(l, rho l^2, mu)` times realizations, described by a
# TOML file ({doc}`../campaigns`). This one has four conditions of three realizations
# each, `T = 5`: seconds on one core (the paper's runs last `T = 5000`).

# %%
from pathlib import Path

from rodfall.figures import fig3_speed, save_figure
from rodfall.sweep import load_campaign, load_spec, run_campaign, write_summary

Path("small.toml").write_text("""
name = "small"
[sweep]
l = [10, 30]
rho_l2 = [1, 5]
realizations = 3
T = 5
sample_dt = 0.01
store_dt = 0.1
seed = 2026
""")
spec = load_spec("small.toml")
print(f"{spec.name}: {spec.n_runs} runs in {len(spec.conditions())} conditions")

# %% [markdown]
# {func}`rodfall.sweep.run_campaign` runs what is missing into the directory (here in this
# process, `workers=1`; the default is a process pool over all CPUs). Running it again
# skips the finished runs.

# %%
for call in ("first", "second"):
    report = run_campaign(spec, "small-campaign", workers=1)
    print(f"{call} call: {report.n_done} done, {report.n_skipped} skipped, "
          f"{report.n_failed} failed in {report.wall_seconds:.2f} s")

# %% [markdown]
# {func}`rodfall.sweep.load_campaign` reads it back; the summary has one row per
# condition (the columns of {func}`rodfall.analysis.summarize_condition`).
# {func}`rodfall.sweep.write_summary` rebuilds `summary.csv` and `summary.parquet`
# (`run_campaign` already did).

# %%
campaign = load_campaign("small-campaign")
print(campaign.status())
summary = write_summary("small-campaign")
print(summary[["l", "rho_l2", "n_runs", "n_trapped", "plateau_speed", "plateau_speed_se"]]
      .to_string(index=False))

# %% [markdown]
# Every paper figure draws from a campaign: Fig. 3 draws the plateau speed of every
# condition there is in its three scalings (with `T = 5` these are the speeds at the end of
# the acceleration, not the paper's plateau). `from_campaign` returns the figure and notes
# on what the campaign lacks.

# %%
fig, notes = fig3_speed.from_campaign(campaign)
save_figure(fig, "fig3-small.png")
print("notes:", notes)

# %% [markdown]
# The same from the command line: `rodfall sweep run small.toml --out small-campaign`,
# then `rodfall figure 3 small-campaign --out fig3-small.png`.
