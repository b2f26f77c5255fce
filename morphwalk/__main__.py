"""``python -m morphwalk``: the command line (see :mod:`morphwalk.cli`)."""

from morphwalk.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
