"""The full default terrain table through a Dask LocalCluster (2 worker processes, 1 thread each), optionally
perturbed (issue 22: the table under last-bit changes, and its cost with Dask; docs/experiments.md, Cost):

    MUJOCO_GL=egl python bench/terrain_table_full_dask.py OUT [--perturb DX]     # 1200 runs

writes the table into OUT (resumable as any terrain table) and OUT/dask_wall.json (the wall time of the runs,
and with the cluster's start). Compare with another table: ``python bench/compare_terrain_tables.py BASE OUT``.
"""
import argparse
import json
import pathlib
import time

if __name__ == "__main__":
    from distributed import Client, LocalCluster

    from zmpmpc.studies import terrain_table as tt

    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--perturb", type=float, default=0.0, help="start offset along x [m] (default 0)")
    a = ap.parse_args()
    spec = tt.TerrainTableSpec(start_offset=(a.perturb, 0.0))
    t0 = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            Client(cl) as client:
        t1 = time.perf_counter()
        tt.terrain_table(pathlib.Path(a.out), spec, scheduler=client)
        t2 = time.perf_counter()
    wall = {"wall_s_with_cluster_start": time.perf_counter() - t0, "wall_s_runs": t2 - t1}
    (pathlib.Path(a.out) / "dask_wall.json").write_text(json.dumps(wall))
    print(wall)
