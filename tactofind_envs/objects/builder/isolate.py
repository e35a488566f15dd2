"""Run functions in isolated worker processes with a time limit: a crash is an outcome, not an end.

Each call runs in its own process forked from a forkserver (started once, with the mesh
libraries preloaded, so a worker starts in milliseconds and shares no state with the caller).
The caller gets an :class:`Outcome` whatever happens in the worker:

``ok``       the function returned (``value``);
``refused``  it raised MeshError (``detail`` is the message: a problem of the input);
``error``    it raised anything else (``detail``: exception type, message, last frame);
``crashed``  the process died without answering (a signal such as SIGSEGV, or ``os._exit``);
``timeout``  it ran past its limit and was killed (SIGKILL).

``threads`` sets OMP_NUM_THREADS in the worker (coacd is OpenMP-parallel: two workers each
running as many threads as there are cores slow each other down severalfold).

A worker whose caller dies (``kill -9``) notices within a second and exits, so no orphan keeps
computing. Functions are named ``"module:function"`` and imported in the worker.
"""

from __future__ import annotations

import contextlib
import dataclasses
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
import traceback
from multiprocessing.connection import wait as mp_wait

STARTUP_GRACE = 60.0  # s a worker may take to start (the first one starts the forkserver)
# Not coacd: its OpenMP runtime must load in the worker, after OMP_NUM_THREADS is set there.
PRELOAD = ["numpy", "trimesh", "manifold3d", "mujoco", "tactofind_envs.objects.builder.stages"]
_CONTEXT = None


def context():
    """The multiprocessing context of every worker (forkserver, libraries preloaded)."""
    global _CONTEXT
    if _CONTEXT is None:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(PRELOAD)
        _CONTEXT = ctx
    return _CONTEXT


@dataclasses.dataclass
class Outcome:
    status: str  # ok | refused | error | crashed | timeout
    value: object = None
    detail: str = ""
    seconds: float = 0.0


def _watch_parent(parent_pid: int) -> None:
    while True:
        time.sleep(0.5)
        try:
            os.kill(parent_pid, 0)
        except ProcessLookupError:
            os._exit(3)
        if os.getppid() == 1:  # re-parented: the forkserver (and so the caller) has gone
            os._exit(3)


def _worker(conn, fn_name: str, args: tuple, parent_pid: int, threads: int | None) -> None:
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    if threads is not None:  # jobs workers x threads each = the cores, not jobs x cores
        os.environ["OMP_NUM_THREADS"] = str(threads)
    conn.send(("started", None, ""))  # the time limit runs from here
    from tactofind_envs.objects.builder.stages import resolve
    from tactofind_envs.objects.errors import MeshError

    try:
        reply = ("ok", resolve(fn_name)(*args), "")
    except MeshError as err:
        reply = ("refused", None, str(err))
    except BaseException as err:  # noqa: BLE001 - everything becomes an outcome
        frame = traceback.extract_tb(err.__traceback__)[-1:]
        where = f" at {frame[0].filename}:{frame[0].lineno}" if frame else ""
        reply = ("error", None, f"{type(err).__name__}: {err}{where}")
    conn.send(reply)
    conn.close()


@contextlib.contextmanager
def _main_hidden():
    """Start a worker without it re-importing the caller's ``__main__`` (a user's script that
    builds an env at top level would otherwise run again in every worker), also from a
    daemonic process."""
    main = sys.modules.get("__main__")
    saved = {k: main.__dict__.pop(k) for k in ("__file__", "__spec__")
             if main is not None and k in main.__dict__}
    if main is not None:
        main.__spec__ = None
    # A daemonic process (an SB3 SubprocVecEnv worker building its env) may not start children;
    # our workers end with their caller anyway (see _watch_parent), so allow it.
    config = mp.current_process()._config
    daemon = config.pop("daemon", None)
    try:
        yield
    finally:
        if daemon is not None:
            config["daemon"] = daemon
        if main is not None:
            main.__dict__.pop("__spec__", None)
            main.__dict__.update(saved)


class Call:
    """One function call running in a worker process."""

    def __init__(self, fn_name: str, args: tuple, limit: float, tag=None,
                 threads: int | None = None):
        ctx = context()
        self.tag, self.limit = tag, float(limit)
        self._recv, send = ctx.Pipe(duplex=False)
        self.process = ctx.Process(target=_worker, args=(send, fn_name, args, os.getpid(), threads),
                                   daemon=True)
        self.start = time.monotonic()
        with _main_hidden():
            self.process.start()
        send.close()
        self.started = False
        self.deadline = self.start + STARTUP_GRACE + self.limit
        self.outcome: Outcome | None = None

    def handles(self) -> list:
        return [self._recv, self.process.sentinel]

    def poll(self) -> Outcome | None:
        """The outcome once the call has ended (killing it past its deadline), else None."""
        if self.outcome is not None:
            return self.outcome
        elapsed = time.monotonic() - self.start
        while self._recv.poll():
            try:
                status, value, detail = self._recv.recv()
            except (EOFError, OSError):
                return self._finish(self._died(), elapsed)
            if status == "started":
                self.started = True
                self.start = time.monotonic()
                self.deadline = self.start + self.limit
                continue
            self.process.join(5)
            if self.process.is_alive():
                self.process.kill()
            return self._finish(Outcome(status, value, detail), time.monotonic() - self.start)
        if not self.process.is_alive() and not self._recv.poll():
            return self._finish(self._died(), elapsed)
        if time.monotonic() >= self.deadline:
            self.kill()
            return self._finish(Outcome("timeout", detail=f"killed after {self.limit:.0f} s"),
                                time.monotonic() - self.start)
        return None

    def _died(self) -> Outcome:
        self.process.join(1)
        code = self.process.exitcode
        if code is not None and code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = f"signal {-code}"
            return Outcome("crashed", detail=f"worker killed by {name}")
        return Outcome("crashed", detail=f"worker exited with code {code} without a result")

    def _finish(self, outcome: Outcome, elapsed: float) -> Outcome:
        outcome.seconds = round(elapsed, 3)
        self.outcome = outcome
        self._recv.close()
        return outcome

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(5)


def wait_any(calls: list[Call], timeout: float) -> list[Call]:
    """Block until a call ends or reaches its deadline (at most ``timeout`` s); the ended calls."""
    pending = [c for c in calls if c.outcome is None]
    if not pending:
        return []
    now = time.monotonic()
    nearest = min(c.deadline for c in pending) - now
    handles = [h for c in pending for h in c.handles()]
    mp_wait(handles, timeout=max(0.0, min(timeout, nearest + 0.01)))
    return [c for c in calls if c.poll() is not None]


def _noop() -> None:
    return None


_WARM = False


def warm_up() -> None:
    """Start the forkserver (it preloads the mesh libraries, a few seconds) before any time
    limit runs, so the first mesh of a process is not charged for it."""
    global _WARM
    if not _WARM:
        run_isolated("tactofind_envs.objects.builder.isolate:_noop", (), STARTUP_GRACE)
        _WARM = True


def run_isolated(fn_name: str, args: tuple, limit: float) -> Outcome:
    """Run one call in a worker and wait for its outcome."""
    call = Call(fn_name, args, limit)
    while call.poll() is None:
        wait_any([call], timeout=1.0)
    return call.outcome


__all__ = ["Outcome", "Call", "wait_any", "run_isolated", "warm_up", "context"]
