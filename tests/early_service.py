"""The suite's shared service started at the end of collection, after a child process has
filled numba's cache during it.

On a fresh clone numba's cache is empty (it is keyed by each kernel file's path and time),
and the first service's two workers each compiled the Monte Carlo and dense-trajectory
kernels at once, all in the setup of the first test that used ``service`` (figures in
bench/README.md). One child compiles them once, started when pytest is configured, so it
runs while the suite is collected; collection waits for it only when a test will use the
service, and starts that service then, whose workers (and every later service's) load the
kernels from the cache while the first tests run. The child is waited for rather than left
to run beside the first tests: those are the flight tests, which fly in real time.
"""

from __future__ import annotations

import os
import subprocess
import sys

from service_harness import REPO

WARM_KERNELS = (
    "from planner.report import dense_kernel; print('dense kernel', dense_kernel.warm_up()); "
    "from planner.risk import compiled; print('Monte Carlo kernels', compiled.warm_up())"
)
"""What the child runs: the kernels every worker's warm-up loads (Planner.warm_up)."""

WARM_TIMEOUT_S = 600.0
"""Far above the compile's 39 s of a core from an empty cache (1.2 s when cached)."""


class KernelWarmUp:
    """The child that compiles (or loads) the kernels, started at once."""

    def __init__(self) -> None:
        self.process = subprocess.Popen(
            [sys.executable, "-c", WARM_KERNELS],
            cwd=REPO,
            env=os.environ.copy(),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
        )

    def wait(self) -> str:
        """Its output once it has ended; a failure is left for the workers' warm-up to
        show again (they compile what the child did not)."""
        try:
            output, _ = self.process.communicate(timeout=WARM_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.stop()
            return f"the kernels' warm-up ran past {WARM_TIMEOUT_S:.0f} s and was stopped"
        return output.decode(errors="replace")

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.communicate()
