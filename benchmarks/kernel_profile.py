"""Where the compiled growth of ``--connected`` spends its time, by ``perf`` (Linux).

``perf`` cannot name numba's functions (their code is JIT memory, with no symbols and no
perf map), so this script prints where each one was put and then maps ``perf``'s samples
onto them. The loops are compiled in this process (a fresh, temporary numba cache), so
every function's address is known; the loops inlined into another (``_meets_group``,
``_float32_slack``, ``_facet_rejects``) count as their caller.

Usage (the benchmark's case: 8 hard contacts on a 2,562-vertex icosphere, one thread)::

    perf record -F 4000 -o k.data python benchmarks/kernel_profile.py record k.json
    perf script -i k.data -F time,ip,dso > k.txt
    python benchmarks/kernel_profile.py map k.txt k.json

``record`` compiles (about 20 s), then grows the regions for ``--seconds`` (6); ``map``
keeps the samples of that last stretch and prints the share of each function, and of
each other library (Python, numpy, libc).
"""

from __future__ import annotations

import argparse
import bisect
import collections
import gc
import json
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def record(addresses: Path, seconds: float) -> None:
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="exgrasp-numba-")  # compile here
    sys.path.insert(0, str(HERE.parent / "src"))
    sys.path.insert(0, str(HERE))
    from run import icosphere, sphere_example

    import exgrasp.core.membership.decide as decide
    import exgrasp.core.membership.kernel as kernel
    import exgrasp.regions.sample as sample
    from exgrasp.core.family import Family
    from exgrasp.core.membership.blas import single_threaded_blas
    from exgrasp.core.membership.threads import use_threads
    from exgrasp.core.task import ball_task
    from exgrasp.regions import compute_regions

    grow, seen = decide.grow_all_prepared, {}

    def keep(*args):  # noqa: ANN002, ANN202
        seen["args"] = args
        return grow(*args)

    sample.grow_all_prepared = keep
    fam = Family.build(sphere_example(8), ball_task(), "quality", 0.5)
    compute_regions(fam, icosphere(4), at="vertices", samples=1, connected=True)
    sample.grow_all_prepared = grow
    yt, joint, threshold, _, indptr, indices, seeds, _ = seen["args"]
    where = {}
    for name, dispatcher in kernel.compiled_loops().items():
        for result in dispatcher.overloads.values():
            module = getattr(result.library, "_final_module", None)
            for fn in [] if module is None else module.functions:
                if not fn.is_declaration:
                    at = result.library.get_pointer_to_function(fn.name)
                    if at:
                        where[f"{name} {fn.name[:80]}"] = at
    addresses.write_text(json.dumps(where))
    # numba's compile leaves many objects behind: frozen, the collector does not walk them in
    # the loop (it took 7 % of the samples), as it does not in a process that loads the cache
    gc.collect()
    gc.freeze()
    print(f"{len(where)} compiled functions; growing for {seconds} s", flush=True)
    with single_threaded_blas(), use_threads(1):
        t0 = time.time()
        while time.time() - t0 < seconds:
            grow(yt, joint, threshold, decide.MembershipStats(), indptr, indices, seeds, None)


def attribute(samples: Path, addresses: Path, seconds: float) -> None:
    where = json.loads(addresses.read_text())
    table = sorted((at, name.split()[0]) for name, at in where.items())
    starts = [at for at, _ in table]
    rows = []
    for line in samples.read_text().splitlines():
        parts = line.split(None, 2)
        if len(parts) == 3:
            try:
                rows.append((float(parts[0].rstrip(":")), int(parts[1], 16), parts[2]))
            except ValueError:
                continue
    end = max(t for t, _, _ in rows)
    rows = [r for r in rows if r[0] > end - seconds]
    count: collections.Counter = collections.Counter()
    for _, ip, dso in rows:
        if "unknown" in dso or "JIT" in dso or "perf-" in dso:  # anonymous (JIT) memory
            k = bisect.bisect_right(starts, ip) - 1
            count[table[k][1] if k >= 0 else "? (unmapped)"] += 1
        else:
            count["library " + dso.strip("()").rsplit("/", 1)[-1]] += 1
    print(f"{len(rows)} samples in the last {seconds} s")
    for name, n in count.most_common(15):
        print(f"{100 * n / len(rows):5.1f} %  {name}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("record", help="compile, write the addresses, grow for a while")
    r.add_argument("addresses", type=Path)
    r.add_argument("--seconds", type=float, default=6.0)
    m = sub.add_parser("map", help="share of each compiled function in perf's samples")
    m.add_argument("samples", type=Path, help="perf script -F time,ip,dso output")
    m.add_argument("addresses", type=Path)
    m.add_argument("--seconds", type=float, default=5.8,
                   help="the last stretch of samples kept (the growth loop)")
    args = ap.parse_args(argv)
    if args.what == "record":
        record(args.addresses, args.seconds)
    else:
        attribute(args.samples, args.addresses, args.seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
