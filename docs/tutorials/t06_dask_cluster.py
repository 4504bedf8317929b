# %% [markdown]
# # Running on a Dask cluster
#
# {func}`rodfall.sweep.run_campaign` with `scheduler=` sends the runs to Dask
# distributed workers instead of a local process pool ({doc}`../cluster`). The workers
# write the run files themselves, so they must see the campaign directory under the same
# path (a shared file system); start them with one thread each, since a run is one
# single-threaded numba kernel. Here the cluster is a `distributed.LocalCluster` with one
# worker; on a real one, only the `Client` line changes:
#
# ```python
# client = Client(scheduler_file="~/sched.json")        # dask scheduler / dask worker
# client = Client(SLURMCluster(cores=16, processes=16, ...))   # dask-jobqueue
# ```

# %%
from distributed import Client, LocalCluster

from rodfall.sweep import load_campaign, parse_spec, run_campaign

spec = parse_spec({"name": "on-dask",
                   "sweep": {"l": [10, 30], "rho_l2": [2.0], "realizations": 2, "T": 3.0,
                             "seed": 5}})

with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None) as cluster, \
        Client(cluster) as client:
    print(f"{len(client.scheduler_info()['workers'])} worker(s) at {cluster.scheduler_address}")
    report = run_campaign(spec, "dask-campaign", scheduler=client)
print(f"{report.n_done} runs done on Dask, {report.n_failed} failed")

# %% [markdown]
# The directory is an ordinary campaign: resumable from any backend (a rerun, local or on
# Dask, skips the finished runs), and the same seeds give the same runs on every backend.

# %%
print(load_campaign("dask-campaign").summary()[["l", "rho_l2", "n_runs", "plateau_speed"]]
      .to_string(index=False))
print(f"rerun locally: {run_campaign(spec, 'dask-campaign', workers=1).n_skipped} skipped")
