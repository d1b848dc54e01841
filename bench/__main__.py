"""``python -m bench`` (``make bench``): every benchmark, one table each.

Issue 39's figures in one run: the default request and what each default costs against
the naive transcription (:mod:`bench.plans.bench_defaults`), the service with distinct
requests and with the repeat mix (:mod:`bench.service.bench_service`), the warm re-plan's
p50/p95/p99 per route (:mod:`bench.replan.bench_replan`: the executor's path, the lean
re-plan, the Newton step).
"""

import sys

from bench.plans import bench_defaults, bench_planner
from bench.replan import bench_replan
from bench.risk import bench_risk
from bench.service import bench_service


def main() -> int:
    quick = "--quick" in sys.argv
    planner_args = ["--per-model", "10", "--paper-repeats", "5", "--no-compile"] if quick else []
    code = bench_planner.main(planner_args)
    defaults_args = ["--per-model", "3", "--naive", "1"] if quick else []
    code = code or bench_defaults.main(defaults_args)
    replan_args = ["--per-model", "2", "--repeats", "3"] if quick else ["--repeats", "5"]
    code = code or bench_replan.main([*replan_args, "--arms", "executor", "lean", "lean-newton"])
    service_args = ["--seconds", "5"] if quick else []
    code = code or bench_service.main(service_args)
    risk_args = ["--repeats", "5"] if quick else []
    return code or bench_risk.main(risk_args)


if __name__ == "__main__":
    raise SystemExit(main())
