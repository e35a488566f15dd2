"""Parallel jobs: map a function over independent units on a local process pool or on Ray.

Every long job of the suite (benchmark tables, RL training seeds, encoder datasets) is a list of
independent units, each fully determined by its own arguments (a seed, a row), so the results do
not depend on the backend, the number of workers or the order in which units finish.

    with make_pool("local", workers=2) as pool:          # or make_pool("ray", address="auto")
        for index, result in pool.imap_unordered(fn, items):
            ...

- ``local`` (the default): a ``concurrent.futures`` process pool; needs nothing beyond the
  standard library. A worker that dies (killed, out of memory, segfault) breaks the pool; the
  units that were running on it are retried on a fresh pool, up to ``retries`` times each.
  Units already finished are kept.
- ``ray``: Ray core tasks (``ray`` is imported only here, when asked for). Without ``address``
  an embedded single-machine Ray is started with ``workers`` CPUs; ``address="auto"`` or
  ``"ray://host:10001"`` joins a running cluster (``ray start --head``). A task whose worker
  dies is re-run by Ray (``max_retries``).

A Python exception raised by ``fn`` is not retried on either backend: it is a bug or a bad
input, and it ends the job (results already yielded stay with the caller, who can resume).
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

BACKENDS = ("local", "ray")
DEFAULT_RETRIES = 3


def default_workers() -> int:
    """Worker processes when none are asked for: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


# -- local: a process pool that survives a dead worker ----------------------------------------
_INSTALLED: dict = {}


def _install(fn) -> None:
    """Pool initializer: keep the unit function once per worker process."""
    _INSTALLED["fn"] = fn


def _call_installed(item):
    return _INSTALLED["fn"](item)


class LocalPool:
    """``workers`` processes (fork where available: injected callables need not pickle)."""

    backend = "local"

    def __init__(self, workers: int | None = None, retries: int = DEFAULT_RETRIES):
        self.workers = int(workers) if workers else default_workers()
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.retries = int(retries)
        methods = mp.get_all_start_methods()
        self._context = mp.get_context("fork" if "fork" in methods else "spawn")
        self.restarts = 0  # pools rebuilt after a worker died (for reports and tests)
        self._executor: ProcessPoolExecutor | None = None
        self._fn = None

    def describe(self) -> str:
        return f"local process pool, {self.workers} worker process{'es' * (self.workers != 1)}"

    def imap_unordered(self, fn: Callable, items: Iterable) -> Iterator[tuple[int, object]]:
        """Yield ``(index, fn(items[index]))`` as units finish."""
        items = list(items)
        if self.workers == 1:  # in process: no pickling, easy debugging
            for i, item in enumerate(items):
                yield i, fn(item)
            return
        todo = list(range(len(items)))[::-1]  # a stack: pop() takes the lowest index
        attempts = [0] * len(items)
        while todo:
            executor = self._executor_for(fn)
            running: dict = {}
            broken = False
            try:
                while todo or running:
                    # At most one unit per worker in flight: a dead worker breaks exactly the
                    # units that were running, and only those are retried.
                    while todo and len(running) < self.workers:
                        i = todo.pop()
                        running[executor.submit(_call_installed, items[i])] = i
                    done, _ = wait(running, return_when=FIRST_COMPLETED)
                    for future in done:
                        i = running.pop(future)
                        try:
                            result = future.result()
                        except BrokenProcessPool:
                            broken = True
                            self._retry(i, attempts, todo)
                            continue
                        yield i, result
                    if broken:
                        for i in running.values():
                            self._retry(i, attempts, todo)
                        running.clear()
                        break
            except BaseException:  # the caller stopped early or a unit raised: drop the pool
                self.close()
                raise
            if broken:
                self.restarts += 1
                self.close()

    def _executor_for(self, fn):
        """The pool's processes, kept between calls with the same ``fn`` (it is installed in
        each worker once, by the initializer, so it need not pickle under fork)."""
        if self._executor is None or self._fn is not fn:
            self.close()
            self._executor = ProcessPoolExecutor(self.workers, mp_context=self._context,
                                                 initializer=_install, initargs=(fn,))
            self._fn = fn
        return self._executor

    def _retry(self, i: int, attempts: list, todo: list) -> None:
        attempts[i] += 1
        if attempts[i] > self.retries:
            raise RuntimeError(f"unit {i}: its worker process died {attempts[i]} times; giving up")
        todo.append(i)

    def close(self) -> None:
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
        self._executor, self._fn = None, None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# -- ray ---------------------------------------------------------------------------------------
def _ray_call(fn, item):
    return fn(item)


class RayPool:
    """Ray core tasks; an embedded local Ray unless ``address`` names a cluster."""

    backend = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None,
                 retries: int = DEFAULT_RETRIES):
        from tactofind_envs.extras import import_extra

        ray = import_extra("ray", "ray")
        self._ray = ray
        self.address = address
        self.retries = int(retries)
        self._owns = not ray.is_initialized()
        if self._owns:
            kwargs = dict(include_dashboard=False, log_to_driver=False, configure_logging=False)
            if address:
                ray.init(address=address, **kwargs)
            else:
                ray.init(num_cpus=int(workers) if workers else default_workers(), **kwargs)
        self.nodes = sum(1 for n in ray.nodes() if n.get("Alive"))
        cpus = int(ray.cluster_resources().get("CPU", 1))
        # One CPU per task: the cluster runs as many units at once as it has CPUs.
        self.workers = min(cpus, int(workers)) if (workers and address) else cpus
        self._remote = ray.remote(num_cpus=1, max_retries=self.retries)(_ray_call)

    def describe(self) -> str:
        where = f"cluster at {self.address}" if self.address else "embedded local Ray"
        return (f"Ray {self._ray.__version__} ({where}), {self.nodes} node"
                f"{'s' * (self.nodes != 1)}, {self.workers} worker CPUs")

    def imap_unordered(self, fn: Callable, items: Iterable) -> Iterator[tuple[int, object]]:
        ray = self._ray
        items = list(items)
        fn_ref = ray.put(fn)
        todo = list(range(len(items)))[::-1]
        running: dict = {}
        limit = 2 * self.workers  # keep every CPU busy without queueing 10,000 tasks at once
        try:
            while todo or running:
                while todo and len(running) < limit:
                    i = todo.pop()
                    running[self._remote.remote(fn_ref, items[i])] = i
                done, _ = ray.wait(list(running), num_returns=1)
                for ref in done:
                    i = running.pop(ref)
                    yield i, ray.get(ref)
        finally:
            for ref in running:
                ray.cancel(ref, force=True)

    def close(self) -> None:
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def make_pool(backend: str = "local", workers: int | None = None, address: str | None = None,
              retries: int = DEFAULT_RETRIES):
    """A ``LocalPool`` or a ``RayPool`` (use as a context manager)."""
    if backend == "local":
        if address:
            raise ValueError("--address names a Ray cluster: use it with --backend ray")
        return LocalPool(workers, retries)
    if backend == "ray":
        return RayPool(workers, address, retries)
    raise ValueError(f"backend={backend!r} is not one of {BACKENDS}")


def add_backend_arguments(parser, workers_default: int | None = None) -> None:
    """The flags every parallel job takes: --backend, --address, --workers."""
    parser.add_argument("--backend", default="local", choices=BACKENDS,
                        help="local: a process pool (default); ray: Ray core tasks")
    parser.add_argument("--address", default=None,
                        help="Ray cluster to join ('auto' after `ray start --head`); "
                             "without it --backend ray starts an embedded local Ray")
    parser.add_argument("--workers", type=int, default=workers_default,
                        help="worker processes (local) or CPUs of the embedded Ray "
                             "(default: the CPUs available)")


def pool_from_args(args, retries: int = DEFAULT_RETRIES):
    return make_pool(args.backend, getattr(args, "workers", None), args.address, retries)
