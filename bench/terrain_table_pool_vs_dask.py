"""The terrain table's two back ends side by side (docs/experiments.md, The terrain table, Cost): the same
12-run table (sideways 14 mm, seeds 0-2, offline/shift/all/qp) with the local process pool (2 workers)
and a Dask LocalCluster (2 worker processes, 1 thread each), fresh folders, one after the other; prints
the wall times and whether the outcomes are the same run for run.

    PYTHONPATH=src MUJOCO_GL=egl python bench/terrain_table_pool_vs_dask.py   # TERRAIN_BENCH_DIR: scratch

TERRAIN_BENCH_LAYOUTS (default 3) sets the layouts per row, so the table has 4 x that many runs.
"""

import json
import os
import shutil
import tempfile
import time

from zmpmpc.studies import terrain_table as tt

OUT = os.environ.get("TERRAIN_BENCH_DIR", os.path.join(tempfile.gettempdir(), "terrain_bench"))
SPEC = tt.TerrainTableSpec(families=["sideways"], heights_mm=[14], adjusters=["offline", "shift", "all", "qp"],
                           layouts=int(os.environ.get("TERRAIN_BENCH_LAYOUTS", "3")))


def key(outcomes):
    return [(o.walked, o.max_footstep_change_m, o.t_end_s) for o in outcomes]


if __name__ == "__main__":
    from distributed import Client, LocalCluster

    for d in ("cost_pool", "cost_dask"):
        shutil.rmtree(os.path.join(OUT, d), ignore_errors=True)
    t = time.perf_counter()
    a, _ = tt.terrain_table(os.path.join(OUT, "cost_pool"), SPEC, workers=2)
    pool = time.perf_counter() - t
    t = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            Client(cl) as client:
        t1 = time.perf_counter()
        b, _ = tt.terrain_table(os.path.join(OUT, "cost_dask"), SPEC, scheduler=client)
        runs = time.perf_counter() - t1
    dask = time.perf_counter() - t
    print(json.dumps({"runs": len(a), "pool_wall_s": round(pool, 1), "dask_wall_s_with_cluster_start": round(dask, 1),
                      "dask_wall_s_runs_only": round(runs, 1), "same_outcomes": key(a) == key(b)}))
