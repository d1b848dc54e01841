"""``python -m bench`` (``make bench``): every benchmark, one table each."""

import sys

from bench.plans import bench_planner
from bench.risk import bench_risk
from bench.service import bench_service


def main() -> int:
    quick = "--quick" in sys.argv
    planner_args = ["--per-model", "10", "--paper-repeats", "5", "--no-compile"] if quick else []
    code = bench_planner.main(planner_args)
    service_args = ["--seconds", "5"] if quick else []
    code = code or bench_service.main(service_args)
    risk_args = ["--repeats", "5"] if quick else []
    return code or bench_risk.main(risk_args)


if __name__ == "__main__":
    raise SystemExit(main())
