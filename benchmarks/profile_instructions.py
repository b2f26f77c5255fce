"""Where inside each compiled function the step spends its time: ``perf`` samples per machine instruction.

Run: nice -n 10 python benchmarks/profile_instructions.py [--n 2000] [--steps 6000] [--frequency 4000]
     [--out DIR]

As ``profile_functions.py`` (a fresh compile into an empty numba cache, ``--n`` walking robots of
``bench_batch.py``, ``perf record -e cpu-clock`` while they walk ``--steps`` more), but each sample of
the compiled code is kept at its instruction: every function with samples is disassembled from memory
(``objdump`` on the bytes of the run loop's library, from the function's address to the next one's)
and written to ``DIR/<function>.txt`` as lines ``samples offset instruction``. Prints, per function,
its share of the samples and how many divisions, square roots, calls and ``lock``-prefixed (atomic)
instructions its code holds. A sample lands on the instruction that waits, often the one after a
long-latency instruction. Needs ``perf`` and ``objdump``; prints numbers only.
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="robots")
    ap.add_argument("--steps", type=int, default=6000, help="sampled steps (after 300 of warm-up)")
    ap.add_argument("--frequency", type=int, default=4000, help="samples per second")
    ap.add_argument("--out", type=Path, default=Path("profile-instructions"), help="folder for the listings")
    args = ap.parse_args()
    for tool in ("perf", "objdump"):
        if shutil.which(tool) is None:
            sys.exit(f"profile_instructions.py needs {tool} on the PATH")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from profile_functions import _short, function_at, sample_walking_robots

    cache, starts, ordered, script, ns = sample_walking_robots(args.n, args.steps, args.frequency)
    total = 0
    per_function: dict[int, collections.Counter[int]] = collections.defaultdict(collections.Counter)
    for line in script.splitlines():
        fields = line.split()
        if not fields:
            continue
        total += 1
        if "[JIT]" in line or "[unknown]" in line:
            ip = int(fields[0], 16)
            start = function_at(ordered, ip)
            if start is not None:
                per_function[start][ip] += 1
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"# {args.n} robots x {args.steps} steps while walking: {ns:.0f} CPU ns per robot-step, {total} samples; "
          f"listings in {args.out}/")
    print(f"{'share':>6} {'ns':>6} {'div':>4} {'sqrt':>4} {'call':>4} {'lock':>4}  function")
    for start, counts in sorted(per_function.items(), key=lambda kv: -sum(kv[1].values())):
        k = ordered.index(start)
        end = min(ordered[k + 1] if k + 1 < len(ordered) else start + (1 << 16), max(counts) + 64)
        raw = Path(cache) / "function.bin"
        raw.write_bytes(ctypes.string_at(start, end - start))
        listing = subprocess.run(["objdump", "-D", "-b", "binary", "-mi386:x86-64", f"--adjust-vma={start:#x}",
                                  "--no-show-raw-insn", str(raw)], capture_output=True, text=True).stdout
        lines, kinds = [], collections.Counter()
        for text in listing.splitlines():
            m = re.match(r"\s*([0-9a-f]+):\s*(.*)", text)
            if not m:
                continue
            address, instruction = int(m.group(1), 16), m.group(2)
            kinds["div"] += "div" in instruction.split()[0] if instruction.split() else 0
            kinds["sqrt"] += "sqrt" in instruction
            kinds["call"] += instruction.startswith("call")
            kinds["lock"] += instruction.startswith("lock")
            lines.append(f"{counts.get(address, 0):6d} {address - start:6x}  {instruction}")
        name = _short(starts[start])
        (args.out / f"{name}.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
        share = sum(counts.values()) / total
        print(f"{100 * share:5.1f}% {ns * share:6.1f} {kinds['div']:4d} {kinds['sqrt']:4d} {kinds['call']:4d} "
              f"{kinds['lock']:4d}  {name}")
    shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
