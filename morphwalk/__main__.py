"""``python -m morphwalk``: the command line (see :mod:`morphwalk.cli`)."""

from morphwalk.cli import console_main

if __name__ == "__main__":
    raise SystemExit(console_main())
