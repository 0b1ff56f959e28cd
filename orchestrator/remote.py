"""An FMU hosted in a worker process, so that the master can step it while it steps another one.

CPython runs one thread of Python at a time, and our FMUs are Python (pythonfmu), so two FMUs in
one process never run at the same time.  In a Gauss-Seidel macro step some components do not
depend on each other (in Ariane-4: the controller and the target both read only values at ``t``,
the chaser reads both of them at ``t + h``); :class:`RemoteSlave` puts one of them in its own
process, and :meth:`orchestrator.master.Master.do_step` posts its step, steps the local
component, then collects the remote one.  The results are bit for bit those of the serial
schedule: every component gets the same inputs, the same floating-point code runs on the same
machine.

Two channels join the master and the worker (``python -m orchestrator.remote``):

* a socket carrying pickled calls of fmpy's ``FMU2Slave`` methods (instantiate, parameters,
  initialisation, FMU states, terminate) and the FMU's log messages;
* a shared-memory block (``mmap`` of a file in the run's work folder) for the per-step work: the
  master writes the inputs into the input buffer and a command number, the worker, spinning on
  that number, calls ``fmi2SetReal``, ``fmi2DoStep`` and ``fmi2GetReal`` on the shared buffers and
  publishes the status and the number back.  A round trip costs about 1 us (bench/cases_bench.py).

The protocol relies on stores becoming visible in program order (the data before the command
number), which x86-64 guarantees (total store order); :func:`supported` says whether this
machine qualifies.  The worker ignores SIGINT (Ctrl-C reaches the whole process group: the
master stops the run cleanly and ends the worker) and ends when the master's socket closes.
Waiting for a step spins for 20 milliseconds, then sleeps in short polls, so an idle worker
costs almost nothing.
"""
from __future__ import annotations

import ctypes
import gc
import mmap
import os
import pickle
import platform
import signal
import socket
import subprocess
import sys
import time
from multiprocessing.connection import Connection
from pathlib import Path

# control block: int64 slots at the start of the shared memory
SEQ, DONE, CMD, COUNT, STATUS_, FAILED, LOGS = range(7)
N_CTL = 8
# commands (CMD): one macro step (set the per-step inputs, do, get the per-step outputs), or one
# FMI call on the shared buffers
STEP, SET, DO, GET_OUT, GET_REC = 1, 2, 3, 4, 5
FUNCTIONS = {1: "fmi2SetReal", 2: "fmi2DoStep", 3: "fmi2GetReal"}    # FAILED -> function name

SPIN_S = 0.02           # how long a waiting side spins before it sleeps in polls
_YOUNG = 100_000         # young-generation threshold of the worker's collector (master.lean_gc)
_REPO = Path(__file__).resolve().parents[1]


def usable_cpus() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                       # not Linux
        return os.cpu_count() or 1


def supported(need_cpus: bool = True) -> bool:
    """True on machines where the shared-memory protocol is safe, x86-64 (total store order)
    under a POSIX system (the worker gets its socket by ``pass_fds``), and (``need_cpus``) can
    help: at least two CPUs this process may run on."""
    x86 = platform.machine().lower() in ("x86_64", "amd64")
    return x86 and os.name == "posix" and (usable_cpus() >= 2 or not need_cpus)


class RemoteError(RuntimeError):
    """A call in the worker raised (its text), or the worker process ended."""


class _Handle:
    """Stands for a worker-side object that cannot cross processes (an fmi2FMUstate)."""

    def __init__(self, key: int):
        self.key = key


def _layout(n_in: int, n_out: int, n_rec: int) -> tuple[int, int, int, int, int]:
    """Byte offsets of t/h, inputs, outputs, record-only outputs, and the total size."""
    times = N_CTL * 8
    inputs = times + 16
    outputs = inputs + 8 * n_in
    recs = outputs + 8 * n_out
    return times, inputs, outputs, recs, max(recs + 8 * n_rec, mmap.PAGESIZE)


class _Shared:
    """The ctypes views of one shared-memory block (same layout on both sides)."""

    def __init__(self, path: Path, n_in: int, n_out: int, n_rec: int, create: bool):
        times, inputs, outputs, recs, size = _layout(n_in, n_out, n_rec)
        with open(path, "w+b" if create else "r+b") as f:
            if create:
                f.truncate(size)
            self.mm = mmap.mmap(f.fileno(), size)
        self.ctl = (ctypes.c_int64 * N_CTL).from_buffer(self.mm)
        self.t = ctypes.c_double.from_buffer(self.mm, times)
        self.h = ctypes.c_double.from_buffer(self.mm, times + 8)
        self.in_buf = (ctypes.c_double * n_in).from_buffer(self.mm, inputs)
        self.out_buf = (ctypes.c_double * n_out).from_buffer(self.mm, outputs)
        self.rec_buf = (ctypes.c_double * n_rec).from_buffer(self.mm, recs)


class RemoteFMU:
    """The master's side of a worker process: fmpy ``FMU2Slave`` methods called by name in the
    worker (``remote.setReal(vr, values)`` and so on), plus the shared-memory step commands."""

    def __init__(self, name: str, work_dir: Path):
        self.name = name
        self.work_dir = work_dir
        ours, theirs = socket.socketpair()
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(_REPO)] + [p for p in [env.get("PYTHONPATH")] if p])
        try:
            self.proc = subprocess.Popen([sys.executable, "-m", "orchestrator.remote", str(theirs.fileno())],
                                         pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL)
        except (OSError, ValueError) as exc:
            ours.close()
            raise RemoteError(f"cannot start the worker process of '{name}': {exc}") from None
        finally:
            theirs.close()
        self.conn = Connection(ours.detach())
        self.shared: _Shared | None = None
        self._seq = 0
        self._logs_seen = 0
        self.on_log = lambda status, text: None      # set by the master
        self.closed = False

    # --- calls through the socket ---------------------------------------------------------------

    def call(self, method: str, *args, **kwargs):
        """Call ``method`` of the worker's FMU2Slave (or of the worker itself) and return its
        result; the FMU's log messages of the call are handed to :attr:`on_log` first."""
        if self.closed:
            raise RemoteError(f"the worker process of '{self.name}' has ended")
        try:
            self.conn.send((method, args, kwargs))
            ok, result, logs = self.conn.recv()
        except (EOFError, OSError):
            raise RemoteError(self._death()) from None
        for status, text in logs:
            self.on_log(status, text)
        if not ok:
            raise RemoteError(result)
        return result

    def __getattr__(self, method: str):
        if method.startswith("_"):
            raise AttributeError(method)
        return lambda *args, **kwargs: self.call(method, *args, **kwargs)

    def instantiate(self, callbacks=None, loggingOn=False, **kwargs):   # noqa: N803 (fmpy's name)
        """The worker makes its own callbacks (its logger forwards the messages here)."""
        return self.call("instantiate", loggingOn=loggingOn, **kwargs)

    def attach(self, n_in: int, n_out: int, n_rec: int, in_vr, out_vr, rec_vr, n_in_step: int,
               n_out_step: int) -> _Shared:
        """Create the shared buffers and tell the worker the value references they carry."""
        path = self.work_dir / f"{self.name}.shm"
        self.shared = _Shared(path, n_in, n_out, n_rec, create=True)
        self.call("_attach", str(path), list(in_vr), list(out_vr), list(rec_vr), n_in_step, n_out_step)
        return self.shared

    # --- commands through shared memory ---------------------------------------------------------

    def post(self, command: int, count: int = 0, t: float = 0.0, h: float = 0.0) -> None:
        """Start ``command`` in the worker; :meth:`wait` collects it."""
        s = self.shared
        s.ctl[CMD] = command
        s.ctl[COUNT] = count
        s.t.value = t
        s.h.value = h
        self._seq += 1
        s.ctl[SEQ] = self._seq                   # last: the worker starts when it sees this

    def post_step(self, t: float, h: float) -> None:
        """Start one macro step (per-step inputs already in the shared input buffer)."""
        s = self.shared
        s.ctl[CMD] = STEP
        s.t.value = t
        s.h.value = h
        self._seq += 1
        s.ctl[SEQ] = self._seq

    def wait(self) -> tuple[int, int]:
        """Wait for the posted command: ``(fmi2Status, failed)``, ``failed`` the key of
        :data:`FUNCTIONS` of the call that failed (0: none)."""
        ctl, seq = self.shared.ctl, self._seq
        if ctl[DONE] != seq:
            spins = 0
            t_sleep = None
            while ctl[DONE] != seq:
                spins += 1
                if spins & 4095 == 0:
                    if self.proc.poll() is not None:
                        self.closed = True
                        raise RemoteError(self._death())
                    now = time.perf_counter()
                    if t_sleep is None:
                        t_sleep = now + SPIN_S
                    elif now > t_sleep:
                        time.sleep(0.0002)       # a long FMU step: stop burning the core
        if ctl[LOGS] != self._logs_seen:
            self.call("_logs")                   # hands them to on_log
            self._logs_seen = ctl[LOGS]
        return ctl[STATUS_], ctl[FAILED]

    def command(self, command: int, count: int = 0, t: float = 0.0, h: float = 0.0) -> int:
        self.post(command, count, t, h)
        return self.wait()[0]

    # --- the end ---------------------------------------------------------------------------------

    def _death(self) -> str:
        code = self.proc.poll()
        if code is None:
            return f"the worker process of '{self.name}' stopped answering"
        how = f"signal {-code}" if code < 0 else f"exit status {code}"
        return f"the worker process of '{self.name}' ended ({how})"

    def close(self) -> None:
        """End the worker (after terminate/freeInstance, or to clean up after an error)."""
        if self.closed:
            return
        self.closed = True
        try:
            self.conn.send(("_exit", (), {}))
        except OSError:
            pass
        self.conn.close()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        if self.shared is not None:
            s, self.shared = self.shared, None
            del s.ctl, s.t, s.h, s.in_buf, s.out_buf, s.rec_buf
            try:
                s.mm.close()
            except BufferError:                  # a caller still holds a view: the OS frees it
                pass


# --- the worker --------------------------------------------------------------------------------

class _Worker:
    """Serves one FMU: socket calls and shared-memory commands (``python -m orchestrator.remote``)."""

    def __init__(self, conn: Connection):
        self.conn = conn
        self.fmu = None
        self.shared: _Shared | None = None
        self.logs: list[tuple[int, str]] = []
        self.n_logs = 0
        self.handles: dict[int, object] = {}
        self.running = True

    # socket calls -------------------------------------------------------------------------------

    def _open(self, guid, unzip, model_identifier, instance_name):
        from fmpy.fmi2 import FMU2Slave
        self.fmu = FMU2Slave(guid=guid, unzipDirectory=unzip, modelIdentifier=model_identifier,
                             instanceName=instance_name)

    def _instantiate(self, **kwargs):
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)

        def log(env, instance, status, category, message):
            self.logs.append((status, message.decode("utf-8", "replace") if message else ""))
            self.n_logs += 1
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        cb.stepFinished = fmi2StepFinishedTYPE()
        self._callbacks = cb
        self.fmu.instantiate(callbacks=cb, **kwargs)
        bare = ctypes.CFUNCTYPE(ctypes.c_int)
        f = self.fmu._functions
        self.comp = ctypes.c_void_p(self.fmu.component)
        self.true = ctypes.c_int(1)              # fmi2Boolean noSetFMUStatePriorToCurrentPoint
        self.get, self.set, self.do = (bare(ctypes.cast(f[name], ctypes.c_void_p).value)
                                       for name in ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep"))

    def _attach(self, path, in_vr, out_vr, rec_vr, n_in_step, n_out_step):
        from fmpy.fmi2 import fmi2ValueReference
        self.shared = _Shared(Path(path), len(in_vr), len(out_vr), len(rec_vr), create=False)
        self.in_vr = (fmi2ValueReference * len(in_vr))(*in_vr)
        self.out_vr = (fmi2ValueReference * len(out_vr))(*out_vr)
        self.rec_vr = (fmi2ValueReference * len(rec_vr))(*rec_vr)
        self.c_in_step, self.c_out_step = ctypes.c_size_t(n_in_step), ctypes.c_size_t(n_out_step)
        s = self.shared
        self.set_args = (self.comp, self.in_vr, self.c_in_step, s.in_buf)
        self.do_args = (self.comp, s.t, s.h, self.true)
        self.get_args = (self.comp, self.out_vr, self.c_out_step, s.out_buf)

    def _logs(self):
        return None                              # the reply carries them

    def _exit(self):
        self.running = False

    def handle(self, message) -> None:
        method, args, kwargs = message
        try:
            args = [self.handles[a.key] if isinstance(a, _Handle) else a for a in args]
            if method == "instantiate":
                result = self._instantiate(**kwargs)
            elif method.startswith("_"):
                result = getattr(self, method)(*args, **kwargs)
            else:
                result = getattr(self.fmu, method)(*args, **kwargs)
                if method == "freeFMUstate":
                    self.handles = {k: v for k, v in self.handles.items() if v is not args[0]}
            if result is not None and not isinstance(result, (bool, int, float, str, bytes, list, tuple)):
                key = len(self.handles) + 1
                while key in self.handles:
                    key += 1
                self.handles[key] = result
                result = _Handle(key)
            reply = (True, result, self.logs)
        except Exception as exc:                 # sent back: the master raises it with its text
            reply = (False, str(exc) or type(exc).__name__, self.logs)
        self.logs = []
        try:
            self.conn.send(reply)
        except (pickle.PicklingError, TypeError) as exc:
            self.conn.send((False, f"the result of {method} cannot be sent: {exc}", []))

    # shared-memory commands ---------------------------------------------------------------------

    def execute(self) -> None:
        s = self.shared
        ctl = s.ctl
        command = ctl[CMD]
        failed = 0
        if command == STEP:                      # the hot path: argument tuples made in _attach
            status = self.set(*self.set_args)
            if status > 1:
                failed = 1
            else:
                st = self.do(*self.do_args)
                if st > 1:
                    status, failed = st, 2
                else:
                    status |= st                 # fmi2OK 0 or fmi2Warning 1 so far
                    st = self.get(*self.get_args)
                    if st > 1:
                        status, failed = st, 3
                    else:
                        status |= st
        elif command == SET:
            status = self.set(self.comp, self.in_vr, ctypes.c_size_t(ctl[COUNT]), s.in_buf)
        elif command == DO:
            status = self.do(self.comp, s.t, s.h, self.true)
        elif command == GET_OUT:
            status = self.get(self.comp, self.out_vr, ctypes.c_size_t(ctl[COUNT]), s.out_buf)
        elif command == GET_REC:
            status = self.get(self.comp, self.rec_vr, ctypes.c_size_t(ctl[COUNT]), s.rec_buf)
        else:
            status = 4
        ctl[STATUS_] = status
        ctl[FAILED] = failed
        ctl[LOGS] = self.n_logs
        ctl[DONE] = ctl[SEQ]                     # last: the master reads the results after this

    def serve(self) -> None:
        conn = self.conn
        seen = 0
        while self.running:
            s = self.shared
            if s is None:
                self.handle(conn.recv())
                continue
            if not gc.isenabled() or gc.get_threshold()[0] != _YOUNG:
                # the stepping loop's garbage collection, as the master's (master.lean_gc): the
                # FMU's objects frozen out of the scans, a young collection every _YOUNG
                # allocations instead of every 700 (the step allocates many short-lived tuples)
                gc.freeze()
                gc.set_threshold(_YOUNG, *gc.get_threshold()[1:])
            ctl = s.ctl
            spins = 0
            t_sleep = None
            while True:                          # spin on the command number, then sleep in polls
                if ctl[SEQ] != seen:
                    seen = ctl[SEQ]
                    self.execute()
                    spins = 0
                    t_sleep = None
                    continue
                spins += 1
                if spins & 1023 == 0:
                    now = time.perf_counter()
                    if t_sleep is None:
                        t_sleep = now + SPIN_S
                    if conn.poll(0.0005 if now > t_sleep else 0):
                        break
            self.handle(conn.recv())


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C: the master stops the run and us
    conn = Connection(int(argv[0]))
    worker = _Worker(conn)
    try:
        worker.serve()
    except (EOFError, OSError):                  # the master has gone
        return 0
    return 0


if __name__ == "__main__":
    # the worker's classes must be orchestrator.remote's (what the master unpickles), not __main__'s
    from orchestrator.remote import main as _main
    sys.exit(_main())
