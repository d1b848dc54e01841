"""The suite's shared service started while the first tests run, after a child process has
filled numba's cache.

On a fresh clone numba's cache is empty (it is keyed by each kernel file's path and time),
and the first service's two workers each compiled the Monte Carlo and dense-trajectory
kernels at once, all in the setup of the first test that used ``service`` (figures in
bench/README.md). One child compiles them once while the flight tests run; the shared
service starts as soon as it ends, and its workers, and every later service, load the
kernels from the cache. The child is not niced: niced, it starved under the other load of
a shared 2-core machine and the first service test still waited for it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

from service_harness import REPO, Server

WARM_KERNELS = (
    "from planner.report import dense_kernel; print('dense kernel', dense_kernel.warm_up()); "
    "from planner.risk import compiled; print('Monte Carlo kernels', compiled.warm_up())"
)
"""What the child runs: the kernels every worker's warm-up loads (Planner.warm_up)."""

WARM_TIMEOUT_S = 600.0


class EarlyService:
    """The shared :class:`Server`, started from a thread once the kernels are compiled."""

    def __init__(self, data_dir: Path, env: dict[str, str]):
        self.server = Server(data_dir, env=env)
        self.kernel_log = data_dir.parent / "warm-kernels.log"
        self.kernel_returncode: int | None = None
        self._closed, self._lock = False, threading.Lock()
        self._thread = threading.Thread(target=self._run, name="early-service", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        with open(self.kernel_log, "wb") as log:
            try:
                done = subprocess.run(
                    [sys.executable, "-c", WARM_KERNELS],
                    cwd=REPO,
                    env=os.environ.copy(),
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    timeout=WARM_TIMEOUT_S,
                )
                self.kernel_returncode = done.returncode
            except subprocess.TimeoutExpired:
                self.kernel_returncode = -1
        # Started whatever the child did: its failure shows again in the workers' warm-up;
        # not once the session has ended (an interrupted run would leave it behind).
        with self._lock:
            if not self._closed:
                self.server.start()

    def close(self) -> None:
        """Stop the server, or keep it from starting if the thread has not started it."""
        with self._lock:
            self._closed = True
            self.server.cleanup()

    def ready(self) -> Server:
        """The started server once it is ready (the thread joined first)."""
        self._thread.join()
        self.server.wait_ready()
        return self.server
