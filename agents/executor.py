"""Executors for independent tasks (episodes, training runs): local processes or Ray.

Both return results in task order, so the same seeds give the same numbers on any backend.
Workers limit BLAS to one thread (small matrix products are several times slower with more on
this class of machine).
"""

from __future__ import annotations

import os
import weakref
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from wing_env.config import ConfigError

__all__ = ["LocalExecutor", "RayExecutor", "make_executor"]


def _init_worker() -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def _call(fn_task: tuple[Callable[[Any], Any], Any]) -> Any:
    fn, task = fn_task
    return fn(task)


class LocalExecutor:
    """Run tasks in this process (workers = 1) or in a process pool.

    Parameters
    ----------
    workers : int or None
        Number of processes; None = ``os.cpu_count()``; 1 = in-process.

    Notes
    -----
    The pool is started at the first parallel ``map`` and kept for the next ones (a worker
    imports torch, SB3 and the env once, not once per map); :meth:`close` or garbage collection
    of the executor shuts it down.
    """

    def __init__(self, workers: int | None = 1) -> None:
        if workers is not None and workers < 1:
            raise ConfigError(f"workers = {workers}: must be >= 1")
        self.workers = workers or os.cpu_count() or 1
        self._pool: ProcessPoolExecutor | None = None
        self._finalizer: weakref.finalize | None = None

    def map(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> list[Any]:
        """Results of fn(task) in task order."""
        if self.workers == 1 or len(tasks) <= 1:
            from threadpoolctl import threadpool_limits

            with threadpool_limits(1):
                return [fn(t) for t in tasks]
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, initializer=_init_worker)
            self._finalizer = weakref.finalize(self, self._pool.shutdown)
        try:
            return list(self._pool.map(_call, [(fn, t) for t in tasks], chunksize=4))
        except BaseException:
            self.close()  # a failed task or a broken pool: the next map starts a fresh one
            raise

    def close(self) -> None:
        """Shut the worker processes down (a later ``map`` starts new ones)."""
        if self._finalizer is not None:
            self._finalizer()
        self._pool = self._finalizer = None


class RayExecutor:
    """Run tasks as Ray remote functions (``ray.init()`` locally unless an address is given).

    Parameters
    ----------
    address : str or None
        Ray cluster address; None starts (or joins) a local instance.
    num_cpus : int or None
        CPUs for a local instance.
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError(
                "backend = ray: the ray package is not installed (pip install 'wing-env[ray]')"
            ) from None
        self._ray = ray
        if not ray.is_initialized():
            ray.init(
                address=address,
                num_cpus=num_cpus,
                include_dashboard=False,
                log_to_driver=False,
                ignore_reinit_error=True,
            )

    def map(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> list[Any]:
        """Results of fn(task) in task order."""
        ray = self._ray
        remote = ray.remote(num_cpus=1)(_remote_call)
        return ray.get([remote.remote(fn, t) for t in tasks])


def _remote_call(fn: Callable[[Any], Any], task: Any) -> Any:
    _init_worker()
    return fn(task)


def make_executor(
    backend: str = "local", workers: int | None = 1, address: str | None = None
) -> LocalExecutor | RayExecutor:
    """Executor by name: ``local`` (processes) or ``ray``."""
    if backend == "local":
        return LocalExecutor(workers)
    if backend == "ray":
        return RayExecutor(address, workers)
    raise ConfigError(f"backend = {backend!r}: allowed local, ray")
