"""Where the compiled step spends its time, by function: samples of Linux ``perf`` mapped onto the
kernel's machine code.

Run: nice -n 10 python benchmarks/profile_functions.py [--n 2000] [--steps 8000] [--frequency 1000]

Compiles the kernel into an empty numba cache (so that its machine code can be inspected: about 20 s),
walks ``--n`` robots of ``bench_batch.py``'s random Simulation-A commands for 300 steps, then samples
the process with ``perf record -e cpu-clock`` (a software clock: no hardware counters needed) while
they walk ``--steps`` more. Each sample's address is attributed to the compiled function it falls in
(their addresses come from numba's own library of the serial run loop; a function LLVM inlined counts
in its caller) or to the shared-library symbol ``perf`` names (the maths library's ``atan``, ``exp``,
``sincos`` …). Prints every function's share of the samples and that share of the measured CPU time
per robot-step. Needs ``perf`` on the PATH and permission to sample the process; prints numbers only.
"""

from __future__ import annotations

import argparse
import bisect
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _short(symbol: str) -> str:
    """``_ZN9morphwalk4feet10controller8retargetB…`` → ``feet.controller.retarget``."""
    body = re.sub(r"B\d+v\d+B.*$", "", symbol.removeprefix("_ZN"))
    parts, i = [], 0
    while i < len(body) and body[i].isdigit():
        j = i
        while body[j].isdigit():
            j += 1
        length = int(body[i:j])
        parts.append(body[j:j + length])
        i = j + length
    return ".".join(parts[1:] if parts and parts[0] == "morphwalk" else parts) or symbol


def sample_walking_robots(n: int, steps: int, frequency: int) -> tuple[str, dict[int, str], list[int], str, float]:
    """Compile the kernel into a fresh numba cache, walk ``n`` robots 300 steps, then sample the process
    with ``perf record -e cpu-clock`` at ``frequency`` per second while they walk ``steps`` more.

    Returns the cache folder (the caller removes it), the serial run loop's compiled functions by start
    address, those addresses sorted, ``perf script``'s lines (``ip sym dso``) and the CPU ns per
    robot-step of the sampled steps.
    """
    cache = tempfile.mkdtemp(prefix="morphwalk-profile-")
    os.environ["NUMBA_CACHE_DIR"] = cache                      # a fresh compile: its code can be inspected
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_batch as bb
    import numba

    from morphwalk.engine import kernel

    numba.set_num_threads(1)
    robots = bb.robots(n)
    robots.advance(300)
    loop = kernel.run_serial
    signature = loop.signatures[0]
    library = loop.overloads[signature].library
    names = set(re.findall(r"^(_ZN[^\s:]*):$", loop.inspect_asm(signature), re.M))
    starts = {library.get_pointer_to_function(name): name for name in names}
    starts = {address: name for address, name in starts.items() if address}
    data = Path(cache) / "perf.data"
    recorder = subprocess.Popen(["perf", "record", "-q", "-e", "cpu-clock", "-F", str(frequency), "-p",
                                 str(os.getpid()), "-o", str(data)], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    time.sleep(1.0)                                            # perf attaches
    cpu = time.process_time()
    robots.advance(300 + steps)
    ns = 1e9 * (time.process_time() - cpu) / (n * steps)
    recorder.send_signal(2)
    recorder.wait()
    script = subprocess.run(["perf", "script", "-i", str(data), "-F", "ip,sym,dso"], capture_output=True,
                            text=True, check=True).stdout
    return cache, starts, sorted(starts), script, ns


def function_at(ordered: list[int], ip: int) -> int | None:
    """The start address of the compiled function a sampled address ``ip`` falls in (``ordered``: the
    sorted starts), or None when it lies before them all or more than 1 MiB past the nearest."""
    k = bisect.bisect_right(ordered, ip) - 1
    return ordered[k] if k >= 0 and ip - ordered[k] < 1 << 20 else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="robots")
    ap.add_argument("--steps", type=int, default=8000, help="sampled steps (after 300 of warm-up)")
    ap.add_argument("--frequency", type=int, default=1000, help="samples per second")
    ap.add_argument("--top", type=int, default=30)
    args = ap.parse_args()
    if shutil.which("perf") is None:
        sys.exit("profile_functions.py needs Linux perf (perf record, perf script) on the PATH")
    cache, starts, ordered, script, ns = sample_walking_robots(args.n, args.steps, args.frequency)
    shutil.rmtree(cache, ignore_errors=True)
    counts: collections.Counter[str] = collections.Counter()
    for line in script.splitlines():
        fields = line.split()
        if not fields:
            continue
        ip = int(fields[0], 16)
        if "[JIT]" in line or "[unknown]" in line:
            start = function_at(ordered, ip)
            name = _short(starts[start]) if start is not None else "compiled code (other)"
        else:
            name = re.sub(r"@.*", "", fields[1]) + " (" + Path(fields[-1].strip("()")).name + ")"
        counts[name] += 1
    total = sum(counts.values())
    print(f"# {args.n} robots x {args.steps} steps while walking: {ns:.0f} CPU ns per robot-step, "
          f"{total} samples ({args.frequency}/s); share of the samples and of the CPU time per robot-step")
    for name, c in counts.most_common(args.top):
        print(f"{100 * c / total:6.1f} %  {ns * c / total:6.1f} ns  {name}")


if __name__ == "__main__":
    main()
