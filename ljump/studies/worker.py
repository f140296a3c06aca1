"""What one sweep case computes, and the worker process that computes cases behind a pipe.

A *task* is a plain dict (picklable, no CasADi objects)::

    {"id", "index", "inputs", "speed", "overrides", "base", "stages", "warm_from"}

and its *record* (what ``cases/<id>.json`` holds) is a JSON-ready dict::

    {"id", "index", "inputs", "speed", "overrides", "stages",
     "status": "ok" | "failed" | "timeout" | "crashed", "error", "error_type",
     "wall_time" [s], "warm_started", "summary": {...}, "result": {...} | None}

Each worker is a separate Python process (``python -m ljump.studies.worker``) that reads tasks
on stdin and writes records on a private copy of stdout, one at a time. A separate process per
worker is what makes a per-case timeout possible: IPOPT cannot be interrupted from another
thread, but its process can be killed. The worker keeps, between tasks, the gaits it solved (one
per speed and gait settings) and its last solution, which starts the next case of the same
warm-start chain (``warm_from`` names it).
"""

from __future__ import annotations

import math
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, BinaryIO

_HEADER = struct.Struct("!Q")  # frame length prefix (bytes)


# ----------------------------------------------------------------------------------------------
# The computation of one case (runs inside a worker process)
# ----------------------------------------------------------------------------------------------

@dataclass
class WorkerState:
    """What a worker keeps between cases: solved gaits and its last solution."""

    gaits: dict[Any, Any] = field(default_factory=dict)
    last_id: str | None = None
    last: Any = None  # JumpResult (stages full) or StepSolution (stages thrust)


def _gait(state: WorkerState, speed: float, config: Any) -> Any:
    from ljump.gait.running import solve_gait

    key = (speed, config.gait, config.model)
    if key not in state.gaits:
        state.gaits[key] = solve_gait(speed, config.gait, config.model)
    return state.gaits[key]


def _deg(rad: float | None) -> float | None:
    return None if rad is None else math.degrees(rad)


# thrust terms that are structure, not limits (not listed among active constraints)
_STRUCTURAL = ("liftoff_spring_force", "spring_force_nonnegative", "touchdown_reachable",
               "liftoff_vertical_velocity")


def summarize(speed: float, gait: Any, thrust: Any, thrust_sim: Any, span: dict[str, float],
              landing: Any = None, tof_error: float | None = None) -> dict[str, Any]:
    """The flat numbers of a case (the results.csv row): SI units, angles in degrees.

    speed_lost [m/s]: approach forward speed (gait TOF v_x) minus v_x at thrust liftoff.
    active_constraints: thrust-step limits that are active (structural terms left out).
    """
    import numpy as np

    from ljump.jump.report import takeoff_angle

    v_lo = np.asarray(thrust_sim.liftoff_velocity, dtype=float)
    approach_vx = float(gait.tof_velocity[0])
    p = thrust.parameters
    active = [n for n, t in thrust.terms.items()
              if t.active and t.kind != "objective" and n not in _STRUCTURAL]
    return {
        "span_total": span.get("total"), "span_takeoff": span.get("takeoff"),
        "span_flight": span.get("flight"), "span_touchdown": span.get("touchdown"),
        "span_thrust_estimate": span.get("thrust_estimate"),
        "takeoff_angle_deg": math.degrees(takeoff_angle(v_lo)),
        "takeoff_speed": float(np.linalg.norm(v_lo)),
        "liftoff_vx": float(v_lo[0]), "liftoff_vz": float(v_lo[2]),
        "approach_vx": approach_vx, "speed_lost": approach_vx - float(v_lo[0]),
        "flight_span_estimate": 2.0 / 9.81 * float(v_lo[0]) * float(v_lo[2]),
        "stance_time": float(thrust_sim.stance_time),
        "peak_grf_spring": float(thrust_sim.peak_vertical_grf_spring),
        "peak_grf_total": float(thrust_sim.peak_vertical_grf_total),
        "theta_deg": math.degrees(p.theta), "phi_deg": math.degrees(p.phi), "l_td": p.l_td,
        "k_s": p.k_s, "b_a": p.b_a,
        "active_constraints": ";".join(active),
        "thrust_status": thrust.status, "thrust_iterations": int(thrust.iterations),
        "landing_status": None if landing is None else landing.status,
        "landing_iterations": None if landing is None else int(landing.iterations),
        "tof_error": tof_error,
    }


def _thrust_only(speed: float, config: Any, gait: Any, warm: Any) -> tuple[Any, dict, dict]:
    """Gait and thrust step only (``stages: thrust``): returns (StepSolution, summary, doc)."""
    from ljump.jump.pipeline import (build_thrust, check_solution, make_transcription,
                                     resimulate)
    from ljump.errors import InfeasibleError
    from ljump.jump.report import step_dict
    from ljump.templates.flight import time_to_height

    problem = build_thrust(gait, config, make_transcription(config.transcription))
    if warm is not None and warm.nlp.x.size != problem.nlp.n_variables:
        warm = None
    sol = problem.solve(warm_start=warm)
    check_solution(sol)
    sim = resimulate(sol, problem.spec, config.model)
    lo_p, lo_v = sim.liftoff_position, sim.liftoff_velocity
    takeoff = float(lo_p[0] - sim.foot_position[0])
    span: dict[str, Any] = {"takeoff": takeoff, "thrust_estimate": None}
    try:
        t_fl = float(time_to_height(lo_p[2], lo_v[2], float(gait.touchdown_height),
                                    config.model.g))
        span["thrust_estimate"] = takeoff + float(lo_v[0]) * t_fl + float(gait.touchdown_span)
    except InfeasibleError:
        # the takeoff-speed objective has no span term, so its optimum may not rise to the
        # gait's touchdown height: the takeoff state is still valid, its span is undefined
        pass
    sens = {n: t.sensitivity for n, t in sol.terms.items()
            if t.active and t.kind == "constraint" and n not in _STRUCTURAL}
    doc = {"speed": speed, "gait": gait.to_dict(),
           "thrust": step_dict(sol, sim, config.gait.p_hip(config.gait.stance_leg),
                               config.thrust.grf_limit),
           "span": span, "sensitivities": sens}
    return sol, summarize(speed, gait, sol, sim, span), doc


def compute(task: dict[str, Any], state: WorkerState) -> dict[str, Any]:
    """Run one task in this process; never raises for a failed case (the record says so)."""
    from ljump.config import load_config
    from ljump.errors import LjumpError
    from ljump.io import to_jsonable

    record: dict[str, Any] = {k: task.get(k) for k in ("id", "index", "inputs", "speed",
                                                        "overrides", "stages")}
    start = time.perf_counter()
    warm = state.last if (task.get("warm_from") is not None
                          and task["warm_from"] == state.last_id) else None
    state.last_id, state.last = None, None
    try:
        config = load_config(task.get("base"), extra=task["overrides"])
        speed = float(task["speed"])
        gait = _gait(state, speed, config)
        if task["stages"] == "thrust":
            sol, summary, doc = _thrust_only(speed, config, gait, warm)
            state.last = sol
        else:
            from ljump.jump.pipeline import optimize_jump
            from ljump.jump.report import result_dict

            result = optimize_jump(speed, config, gait=gait, warm_start=warm)
            summary = summarize(speed, gait, result.thrust, result.thrust_sim, result.span,
                                result.landing, result.tof_error)
            doc = result_dict(result)
            state.last = result
        state.last_id = task["id"]
        record.update(status="ok", error=None, error_type=None, summary=summary,
                      result=to_jsonable(doc))
    except LjumpError as exc:
        record.update(status="failed", error=" ".join(str(exc).split()),
                      error_type=type(exc).__name__, summary={}, result=None)
    except Exception as exc:  # a bug in one case must not stop the sweep; keep its trace
        last = traceback.format_exc().strip().splitlines()[-3:]
        record.update(status="failed", error=f"{type(exc).__name__}: {exc} | "
                      + " | ".join(s.strip() for s in last),
                      error_type=type(exc).__name__, summary={}, result=None)
    record["warm_started"] = warm is not None
    record["wall_time"] = time.perf_counter() - start
    return to_jsonable(record)


# ----------------------------------------------------------------------------------------------
# Framing over pipes
# ----------------------------------------------------------------------------------------------

def write_frame(stream: BinaryIO | IO[bytes], obj: Any) -> None:
    """Write one length-prefixed pickle frame and flush."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEADER.pack(len(data)) + data)
    stream.flush()


def read_frame(stream: BinaryIO | IO[bytes]) -> Any:
    """Read one frame (blocking); None at end of stream."""
    head = stream.read(_HEADER.size)
    if len(head) < _HEADER.size:
        return None
    (n,) = _HEADER.unpack(head)
    data = stream.read(n)
    if len(data) < n:
        return None
    return pickle.loads(data)


class _Deadline(Exception):
    pass


def _read_exact(fd: int, n: int, deadline: float | None) -> bytes | None:
    """n bytes from fd before ``deadline`` (monotonic); None at EOF; _Deadline if too late."""
    chunks: list[bytes] = []
    got = 0
    while got < n:
        wait = None if deadline is None else deadline - time.monotonic()
        if wait is not None and wait <= 0:
            raise _Deadline()
        ready, _, _ = select.select([fd], [], [], wait)
        if not ready:
            raise _Deadline()
        chunk = os.read(fd, n - got)
        if not chunk:
            return None
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


# ----------------------------------------------------------------------------------------------
# The parent's handle on one worker process
# ----------------------------------------------------------------------------------------------

def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """Linux: the worker gets SIGKILL when its parent dies (so kill -9 leaves no orphans)."""
    os.setsid()
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


class ChildWorker:
    """One worker process; :meth:`run` sends a task and waits for its record (or the timeout).

    On a timeout the process is killed (SIGKILL) and the record says ``timeout``; if the process
    dies, ``crashed``. A new process starts on the next task. ``log``: file for the worker's
    stderr (None: discarded).
    """

    def __init__(self, log: Path | None = None) -> None:
        self._log = log
        self._proc: subprocess.Popen[bytes] | None = None

    def _start(self) -> subprocess.Popen[bytes]:
        env = dict(os.environ)
        # one thread per worker: the pool provides the parallelism
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            env[var] = "1"
        src = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        if self._log is not None:
            self._log.parent.mkdir(parents=True, exist_ok=True)
            err: Any = open(self._log, "ab")
        else:
            err = subprocess.DEVNULL
        try:
            self._proc = subprocess.Popen([sys.executable, "-m", "ljump.studies.worker"],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          stderr=err, env=env, preexec_fn=_die_with_parent)
        finally:
            if err is not subprocess.DEVNULL:
                err.close()
        return self._proc

    def run(self, task: dict[str, Any], timeout: float | None = None) -> dict[str, Any]:
        """The record of ``task`` (status timeout / crashed if the process does not answer)."""
        proc = self._proc if self._proc is not None and self._proc.poll() is None else self._start()
        start = time.perf_counter()
        assert proc.stdin is not None and proc.stdout is not None
        try:
            write_frame(proc.stdin, {"op": "case", "task": task})
            deadline = None if timeout is None else time.monotonic() + timeout
            fd = proc.stdout.fileno()
            head = _read_exact(fd, _HEADER.size, deadline)
            body = None if head is None else _read_exact(fd, _HEADER.unpack(head)[0], deadline)
        except _Deadline:
            self.kill()
            return failure_record(task, "timeout", f"case exceeded the timeout of {timeout:g} s",
                                  time.perf_counter() - start)
        except (BrokenPipeError, OSError) as exc:
            body = None
            del exc
        if body is None:
            code = proc.wait()
            self._proc = None
            return failure_record(task, "crashed", f"worker process died (exit status {code})",
                                  time.perf_counter() - start)
        return pickle.loads(body)

    def kill(self) -> None:
        """Kill the worker process now (if running)."""
        if self._proc is not None:
            if self._proc.poll() is None:
                self._proc.kill()
            self._proc.wait()
            self._close_pipes()
            self._proc = None

    def close(self) -> None:
        """Ask the worker to stop; kill it if it does not within a few seconds."""
        if self._proc is None:
            return
        try:
            if self._proc.poll() is None and self._proc.stdin is not None:
                write_frame(self._proc.stdin, {"op": "stop"})
                self._proc.stdin.close()
            self._proc.wait(timeout=5)
        except (OSError, subprocess.TimeoutExpired):
            self._proc.kill()
            self._proc.wait()
        self._close_pipes()
        self._proc = None

    def _close_pipes(self) -> None:
        assert self._proc is not None
        for stream in (self._proc.stdin, self._proc.stdout):
            try:
                if stream is not None:
                    stream.close()
            except OSError:
                pass


def failure_record(task: dict[str, Any], status: str, error: str, wall_time: float
                   ) -> dict[str, Any]:
    """The record of a case that produced no result (timeout, crash, lost worker)."""
    record = {k: task.get(k) for k in ("id", "index", "inputs", "speed", "overrides", "stages")}
    record.update(status=status, error=error, error_type=status, summary={}, result=None,
                  warm_started=False, wall_time=wall_time)
    return record


def run_chain(tasks: list[dict[str, Any]], timeout: float | None = None,
              log: str | None = None) -> list[dict[str, Any]]:
    """Run a warm-start chain in a fresh worker process; the records in order.

    This is what a Dask task calls: the same worker process as the local pool, so the same
    numbers and the same per-case timeout.
    """
    worker = ChildWorker(None if log is None else Path(log))
    try:
        return [worker.run(task, timeout) for task in tasks]
    finally:
        worker.close()


# ----------------------------------------------------------------------------------------------
# Worker process entry point
# ----------------------------------------------------------------------------------------------

def main() -> int:  # pragma: no cover - exercised through ChildWorker in the tests
    """Serve tasks from stdin until 'stop' or end of input."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when workers stop
    frames = os.fdopen(os.dup(1), "wb")
    # IPOPT's banner and any C-level prints must not corrupt the frames: fd 1 -> stderr
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    stdin = sys.stdin.buffer
    state = WorkerState()
    while True:
        msg = read_frame(stdin)
        if msg is None or msg.get("op") == "stop":
            return 0
        try:
            write_frame(frames, compute(msg["task"], state))
        except BrokenPipeError:
            return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
