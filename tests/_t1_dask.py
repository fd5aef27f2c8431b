"""A real Dask LocalCluster for the tests that run work on Dask (sweeps, execution studies,
the portfolio's attempts): one worker process (one thread) on loopback, started by the test
and closed when its work is done.

One worker, not two: the property is that the work runs off this process and comes back the
same, which one worker process shows; each worker process costs a second of CPU to start
(it imports nhplan and CasADi).  Started per test, not once per module or session: an idle
cluster costs about 0.1 s of CPU a second (heartbeats, the system and memory monitors of the
scheduler, the nanny and the worker; measured with psutil over 20 s), more than a start
(about 1.4 s) over a test module's run.
"""

from contextlib import contextmanager


@contextmanager
def local_cluster():
    """The address of a LocalCluster of one worker process (one thread), closed on exit."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, processes=True) as cluster:
        yield cluster.scheduler_address
