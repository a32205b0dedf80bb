"""A Monte Carlo campaign's shards on a Dask cluster, then merged.

Each task runs one shard (`ema.montecarlo(shard=(k, m), ...)`) into a
directory of its own; the merge checks that the shards are one campaign
(same seed, runs, classes, configuration and build) and gives the result
of a single run. On a real cluster, pass `--scheduler ADDRESS` and put
`--work` on a file system every worker sees.

    python examples/python/dask_montecarlo.py --runs 20 --shards 4 --work mc-work
"""

import argparse
import pathlib


def run_shard(k, m, runs, seed, faults, fidelity, work):
    import ema  # imported on the worker

    out = pathlib.Path(work) / f"shard-{k}-of-{m}"
    ema.montecarlo(runs=runs, seed=seed, faults=faults, fidelity=fidelity,
                   out=out, shard=(k, m))
    return str(out)


def main(runs=20, shards=4, seed=0, faults="jam", fidelity="averaged",
         work="mc-work", scheduler=None, workers=2, timeout=None):
    from dask.distributed import Client, LocalCluster, wait

    import ema

    # Absolute: a worker's current directory is not the client's.
    work = pathlib.Path(work).resolve()
    work.mkdir(parents=True, exist_ok=True)
    cluster = None
    if scheduler is None:
        # One thread per worker process: each shard runs its runs on the
        # worker's cores itself.
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                               processes=True, dashboard_address=None)
    client = Client(scheduler or cluster)
    try:
        futures = [
            client.submit(run_shard, k, shards, runs, seed, faults, fidelity, str(work),
                          pure=False)
            for k in range(1, shards + 1)
        ]
        # A worker that cannot run a task (it cannot import this module,
        # say) leaves it pending: a timeout turns that into an error.
        wait(futures, timeout=timeout)
        dirs = client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return ema.montecarlo(merge=dirs, out=work / "merged")


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=20, help="runs per class")
    p.add_argument("--shards", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--faults", default="jam")
    p.add_argument("--fidelity", default="averaged")
    p.add_argument("--work", default="mc-work")
    p.add_argument("--scheduler", help="address of a running Dask scheduler")
    p.add_argument("--workers", type=int, default=2, help="local workers without --scheduler")
    p.add_argument("--timeout", type=float, help="seconds to wait for the shards")
    a = p.parse_args()
    mc = main(a.runs, a.shards, a.seed, a.faults, a.fidelity, a.work, a.scheduler, a.workers,
              a.timeout)
    print(f"merged {mc.runs.num_rows} runs into {mc.out}")
