"""A Dask cluster on this machine's loopback interface, started with Dask's own commands.

For trying ``fuzzydwa bench --scheduler`` without a cluster, and for the tests and the throughput
benchmark: one ``dask scheduler`` and ``n`` single-threaded ``dask worker`` processes on
127.0.0.1, the same commands a user runs on real machines. Needs the ``cluster`` extra.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path
from types import TracebackType
from typing import IO

__all__ = ["LoopbackCluster", "free_port"]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class LoopbackCluster:
    """``with LoopbackCluster(2, workdir) as address:`` — scheduler plus workers, killed on exit.

    Args:
        n_workers: worker processes (one thread each).
        workdir: folder for the processes' logs (``scheduler.log``, ``worker<i>.log``) and the
            workers' local directories.
        timeout_s: how long to wait for every worker to join.
    """

    def __init__(self, n_workers: int, workdir: str | Path, *, timeout_s: float = 60.0) -> None:
        self.n_workers = int(n_workers)
        self.workdir = Path(workdir)
        self.timeout_s = float(timeout_s)
        self.address = f"tcp://127.0.0.1:{free_port()}"
        self._procs: list[subprocess.Popen[bytes]] = []
        self._logs: list[IO[str]] = []

    def _start(self, args: list[str], name: str) -> None:
        dask = Path(sys.executable).parent / "dask"
        log = open(self.workdir / f"{name}.log", "w")  # noqa: SIM115 - closed in __exit__
        self._logs.append(log)
        self._procs.append(subprocess.Popen([str(dask), *args], stdout=log,
                                            stderr=subprocess.STDOUT, cwd=self.workdir))

    def __enter__(self) -> str:
        from distributed import Client

        self.workdir.mkdir(parents=True, exist_ok=True)
        port = self.address.rsplit(":", 1)[1]
        try:
            self._start(["scheduler", "--host", "127.0.0.1", "--port", port,
                         "--no-dashboard"], "scheduler")
            for i in range(1, self.n_workers + 1):
                self._start(["worker", self.address, "--nthreads", "1", "--no-nanny",
                             "--no-dashboard", "--memory-limit", "0", "--name", f"w{i}",
                             "--local-directory", str(self.workdir / f"w{i}")], f"worker{i}")
            deadline = time.monotonic() + self.timeout_s
            while True:
                if any(p.poll() is not None for p in self._procs):
                    logs = "".join(f.read_text() for f in sorted(self.workdir.glob("*.log")))
                    raise RuntimeError(f"a dask process exited:\n{logs}")
                try:
                    with Client(self.address, timeout=2, set_as_default=False) as client:
                        client.wait_for_workers(self.n_workers,
                                                timeout=max(1.0, deadline - time.monotonic()))
                    return self.address
                except (OSError, TimeoutError):
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.3)
        except BaseException:
            self.__exit__(None, None, None)
            raise

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        # Workers first (they say goodbye to the scheduler), then the scheduler.
        for group in (self._procs[1:], self._procs[:1]):
            for p in group:
                p.terminate()
            for p in group:
                try:
                    p.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(timeout=5)
        self._procs.clear()
        for log in self._logs:
            log.close()
        self._logs.clear()
