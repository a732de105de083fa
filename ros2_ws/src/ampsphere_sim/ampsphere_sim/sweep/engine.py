"""Where a sweep runs: in this process, on all local cores, or on a Dask cluster.

``run(task, configs, workers=None, cluster=None)`` returns ``[task(c) for c in configs]``
in the configurations' order, however the runs were spread:

* ``workers=1``: a plain loop in this process (the serial baseline);
* default: a ``concurrent.futures.ProcessPoolExecutor`` with one process per usable core
  (``os.sched_getaffinity``); on Linux the processes fork from this one after it has loaded
  the numba kernel, so no worker compiles it, and each warms once in its initializer;
* ``cluster=ADDRESS`` (``tcp://host:8786``) or a ``distributed.Client``: the tasks go to an
  existing Dask distributed scheduler; every worker warms the kernel once (``Client.run``
  now, and a worker plugin for workers that join later). The workers need this package
  installed (the same version) and its numba cache dir writable.

Every run is independent and deterministic (a fresh Simulator, fixed step), so the rows
do not depend on where or in what order they ran.
"""

from concurrent.futures import ProcessPoolExecutor
import multiprocessing
import os
import sys
from typing import Callable, Dict, List, Optional, Sequence

from ampsphere_sim.sweep.tasks import warm


class ClusterError(RuntimeError):
    """The Dask cluster cannot be reached or used; one line naming the address."""


def local_cores() -> int:
    """Return the number of cores this process may run on."""
    if hasattr(os, 'sched_getaffinity'):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def _serial(task, configs, progress):
    rows = []
    for k, config in enumerate(configs):
        rows.append(task(config))
        if progress:
            progress(k + 1, len(configs))
    return rows


def _local(task, configs, workers, progress):
    warm()  # forked workers inherit the loaded kernel
    method = 'fork' if sys.platform.startswith('linux') else 'spawn'
    ctx = multiprocessing.get_context(method)
    rows: List[Optional[Dict]] = [None] * len(configs)
    with ProcessPoolExecutor(max_workers=min(workers, len(configs)), mp_context=ctx,
                             initializer=warm) as pool:
        chunk = max(1, len(configs) // (4 * workers))
        for k, row in enumerate(pool.map(task, configs, chunksize=chunk)):
            rows[k] = row
            if progress:
                progress(k + 1, len(configs))
    return rows


def _warm_plugin():
    from distributed import WorkerPlugin

    class WarmKernel(WorkerPlugin):
        """Load the numba kernel on every worker as it starts (once per worker)."""

        name = 'ampsphere-warm-kernel'

        def setup(self, worker):
            warm()

    return WarmKernel()


def connect(address: str):
    """Return a ``distributed.Client`` of the scheduler at ``address`` (ClusterError if not)."""
    try:
        from distributed import Client
    except ImportError:
        raise ClusterError('--cluster: Dask distributed is not installed '
                           '(pip install distributed, see requirements.txt)') from None
    try:
        return Client(address, timeout=10, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError('--cluster: cannot connect to %s (%s)'
                           % (address, str(exc).splitlines()[0] if str(exc) else
                              type(exc).__name__)) from None


def _dask(task, configs, client, progress):
    client.register_plugin(_warm_plugin())
    client.run(warm)
    futures = client.map(task, configs, pure=False)
    rows = []
    for future in futures:  # in order: progress counts the rows collected so far
        rows.append(future.result())
        if progress:
            progress(len(rows), len(configs))
    return rows


def run(task: Callable[[Dict], Dict], configs: Sequence[Dict], workers: Optional[int] = None,
        cluster=None, progress: Optional[Callable[[int, int], None]] = None) -> List[Dict]:
    """Run ``task`` on every configuration; return the rows in the configurations' order.

    ``cluster``: a scheduler address or a ``distributed.Client`` (wins over ``workers``);
    ``workers``: local processes (default: every usable core; 1: serial in this process);
    ``progress(done, total)`` is called as runs finish.
    """
    configs = list(configs)
    if not configs:
        return []
    if cluster is not None:
        if isinstance(cluster, str):
            client = connect(cluster)
            try:
                return _dask(task, configs, client, progress)
            finally:
                client.close()
        return _dask(task, configs, cluster, progress)
    workers = local_cores() if workers is None else int(workers)
    if workers < 1:
        raise ValueError('workers: must be >= 1, got %d' % workers)
    if workers == 1 or len(configs) == 1:
        return _serial(task, configs, progress)
    return _local(task, configs, workers, progress)
