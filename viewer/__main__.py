"""``python -m viewer --server URL``: run the operator viewer (options: ``--help``)."""

from viewer.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
