import pytest

from agents.evaluate import evaluate
from agents.executor import LocalExecutor, make_executor


def _square(x):
    return x * x


def test_local_executor_keeps_order():
    assert LocalExecutor(1).map(_square, [3, 1, 2]) == [9, 1, 4]
    assert LocalExecutor(2).map(_square, list(range(10))) == [i * i for i in range(10)]
    with pytest.raises(ValueError, match="workers"):
        LocalExecutor(0)


def _pid(_):
    import os
    import time

    time.sleep(0.1)  # long enough that both workers of the pool take tasks
    return os.getpid()


def _fail(x):
    raise KeyError(x)


def test_local_executor_reuses_its_worker_processes():
    ex = LocalExecutor(2)
    first = set(ex.map(_pid, range(8)))
    kept = ex._pool
    workers = {p.pid for p in kept._processes.values()}
    assert first <= workers
    second = set(ex.map(_pid, range(8)))
    assert ex._pool is kept and second <= workers  # the same processes: one import per worker
    with pytest.raises(KeyError):
        ex.map(_fail, [1, 2])
    assert ex.map(_square, [2, 3]) == [4, 9]  # a fresh pool after the failure
    ex.close()
    ex.close()
    with pytest.raises(ValueError, match="backend"):
        make_executor("dask")


def test_ray_backend_gives_the_same_results():
    ray = pytest.importorskip("ray")
    try:
        ex = make_executor("ray", workers=2)
        assert ex.map(abs, [-1, 2, -3]) == [1, 2, 3]  # importable on the workers
        a = evaluate(["lqr"], "boom", episodes=2, seed=3)
        b = evaluate(["lqr"], "boom", episodes=2, seed=3, executor=ex)
        assert a["results"] == b["results"]
    finally:
        ray.shutdown()
