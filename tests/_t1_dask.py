"""One real Dask LocalCluster for the tests that run work on Dask (sweeps, execution studies,
the portfolio's attempts): started once per test process, with one worker process on
loopback, instead of a cluster of two workers per test (each start costs seconds: the
scheduler, the nanny and a worker process that imports nhplan)."""

from contextlib import contextmanager


@contextmanager
def local_cluster():
    """The address of a LocalCluster of one worker process (one thread), closed on exit."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, processes=True) as cluster:
        yield cluster.scheduler_address
