"""Executors: run warm-start chains of tasks and hand each record back as soon as it exists.

Both executors have one method, ``run(chains, timeout, on_record)``: ``chains`` is a list of
task lists (each chain runs in order on one worker), ``timeout`` the per-case limit [s] or None,
and ``on_record(record)`` is called in the calling thread for every finished case.

- :class:`LocalExecutor`: ``workers`` persistent worker processes on this machine (one thread
  per worker feeds its process and forwards records), records streamed case by case.
- :class:`DaskExecutor`: one Dask task per chain on a ``distributed`` scheduler; each task runs
  its chain in a fresh worker process on the Dask worker (:func:`ljump.studies.worker.run_chain`),
  so the numbers and the timeout behaviour are those of a local run. Records arrive per chain.
"""

from __future__ import annotations

import os
import queue
import threading
import time
from pathlib import Path
from typing import Any, Callable, Protocol, Sequence

from ljump.errors import ConfigError, LjumpError
from ljump.studies.worker import ChildWorker, failure_record

Task = dict[str, Any]
Record = dict[str, Any]
OnRecord = Callable[[Record], None]


class Executor(Protocol):
    """Runs chains of tasks; calls ``on_record`` for each finished case."""

    def run(self, chains: Sequence[Sequence[Task]], timeout: float | None,
            on_record: OnRecord) -> None: ...


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class LocalExecutor:
    """A pool of ``workers`` worker processes; ``log_dir`` gets each worker's stderr."""

    def __init__(self, workers: int | None = None, log_dir: Path | None = None) -> None:
        n = default_workers() if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"--workers={workers!r} is not allowed: expected an integer >= 1")
        self.workers = n
        self.log_dir = log_dir

    def run(self, chains: Sequence[Sequence[Task]], timeout: float | None,
            on_record: OnRecord) -> None:
        todo: queue.Queue[Sequence[Task]] = queue.Queue()
        for chain in chains:
            todo.put(chain)
        done: queue.Queue[Record | None] = queue.Queue()
        stop = threading.Event()
        n = min(self.workers, len(chains))
        children = [ChildWorker(None if self.log_dir is None
                                else self.log_dir / f"worker-{i}.log") for i in range(n)]

        def feed(child: ChildWorker) -> None:
            try:
                while not stop.is_set():
                    try:
                        chain = todo.get_nowait()
                    except queue.Empty:
                        return
                    for task in chain:
                        if stop.is_set():
                            return
                        done.put(child.run(task, timeout))
            finally:
                child.close()
                done.put(None)  # this feeder is finished

        threads = [threading.Thread(target=feed, args=(c,), daemon=True) for c in children]
        for t in threads:
            t.start()
        running = len(threads)
        try:
            while running:
                try:
                    item = done.get(timeout=0.2)  # short waits keep Ctrl-C responsive
                except queue.Empty:
                    continue
                if item is None:
                    running -= 1
                else:
                    on_record(item)
        except BaseException:
            stop.set()
            for c in children:
                c.kill()
            raise


class DaskExecutor:
    """Chains as tasks on the Dask scheduler at ``address`` (e.g. ``tcp://127.0.0.1:8786``)."""

    def __init__(self, address: str, connect_timeout: float = 20.0) -> None:
        if not isinstance(address, str) or "://" not in address:
            raise ConfigError(f"--scheduler={address!r} is not allowed: expected an address "
                              "like tcp://host:8786")
        self.address = address
        self.connect_timeout = connect_timeout
        self._client: Any = None

    def connect(self) -> None:
        """Connect to the scheduler now (so a bad address fails before anything is written)."""
        if self._client is not None:
            return
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
            raise LjumpError(f"--scheduler needs dask.distributed: {exc}") from None
        try:
            self._client = Client(self.address, timeout=self.connect_timeout)
        except (OSError, TimeoutError) as exc:
            raise LjumpError(f"--scheduler={self.address!r}: cannot connect ({exc})") from None

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster keeps running)."""
        if self._client is not None:
            self._client.close()
            self._client = None

    def run(self, chains: Sequence[Sequence[Task]], timeout: float | None,
            on_record: OnRecord) -> None:
        from distributed import as_completed

        from ljump.studies.worker import run_chain

        self.connect()
        client = self._client
        try:
            futures = {}
            for chain in chains:
                chain = list(chain)
                key = f"ljump-sweep-{chain[0]['id']}-{time.time_ns()}"
                fut = client.submit(run_chain, chain, timeout, key=key, pure=False)
                futures[fut] = chain
            for fut in as_completed(list(futures)):
                chain = futures[fut]
                try:
                    records = fut.result()
                except Exception as exc:  # a lost worker: record the chain and go on
                    records = [failure_record(t, "failed", f"dask: {type(exc).__name__}: {exc}",
                                              0.0) for t in chain]
                for record in records:
                    on_record(record)
        finally:
            self.close()
