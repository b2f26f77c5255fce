"""``python -m morphwalk.batch {pushmap,sweep} ...``: the batch tools until the main CLI wires them."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> None:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] not in ("pushmap", "sweep"):
        print("usage: python -m morphwalk.batch {pushmap,sweep} [options]  (-h after the tool for its options)")
        raise SystemExit(2)
    tool, rest = args[0], args[1:]
    if tool == "pushmap":
        from morphwalk.batch.pushmap import main as pushmap_main

        raise SystemExit(pushmap_main(rest))
    ap = argparse.ArgumentParser(prog="python -m morphwalk.batch sweep", description="Run a sweep TOML into a table.")
    ap.add_argument("sweep", help="the sweep TOML file")
    ap.add_argument("out", help="the table (.csv; .parquet beside it with pyarrow)")
    ap.add_argument("--scheduler", default=None, help="a Dask scheduler address, e.g. tcp://host:8786")
    ap.add_argument("--workers", type=int, default=None)
    ns = ap.parse_args(rest)
    from morphwalk.batch.sweep import run_sweep

    result = run_sweep(ns.sweep, ns.out, scheduler=ns.scheduler, workers=ns.workers)
    print(result)


if __name__ == "__main__":
    main()
