"""``python -m firedrop`` is the ``firedrop`` command."""

from firedrop.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
