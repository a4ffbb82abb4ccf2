"""What a cold compile of one task's kernels costs: CPU and wall seconds, and where they go.

    python benchmarks/compile_times.py navigation      # or bar, agent, batch, vector

Compiles the task's kernels (rvq.runs.warmup.compile_task) into a fresh, empty numba
cache directory, so nothing is loaded from the cache, and prints the CPU and wall seconds
of the compile, then each compiled function's own numba timers (``compiler_lock``: its whole
compile, the functions it calls included; ``llvm_lock``: the part in LLVM), slowest first.
CPU seconds are the figure to compare on a shared machine; the wall seconds say how
loaded it was.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time


def default_sample(task: str):
    """The experiment's default config, which the navigation and bar kernels compile for (rvq compile's)."""
    from rvq.experiments.bar import BarConfig
    from rvq.experiments.navigation import NavigationConfig

    return {"navigation": NavigationConfig(), "bar": BarConfig()}.get(task)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", help="navigation, bar, agent, batch or vector")
    args = parser.parse_args(argv)
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="rvq_cold_compile_")  # before numba is imported
    from numba.core.dispatcher import Dispatcher

    from rvq import compiled
    from rvq.runs import warmup

    compiled.kernels()
    load = os.getloadavg()[0]
    wall, cpu = time.perf_counter(), time.process_time()
    warmup.compile_task(args.task, default_sample(args.task))
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(f"{args.task}: {cpu:.1f} s CPU, {wall:.1f} s wall (load average {load:.1f} before, "
          f"{os.getloadavg()[0]:.1f} after)")
    from rvq.compiled import rules
    from rvq.rule import RULES

    functions = [obj for name, m in list(sys.modules.items()) if name.startswith("rvq.") and m is not None
                 for obj in vars(m).values()] + [rules.compiled(r) for r in RULES]
    rows, seen = [], set()
    for obj in functions:
        if isinstance(obj, Dispatcher) and id(obj) not in seen:
            seen.add(id(obj))
            for overload in obj.overloads.values():
                timers = (overload.metadata or {}).get("timers", {})
                rows.append((timers.get("compiler_lock", 0.0), timers.get("llvm_lock", 0.0), obj.py_func.__qualname__))
    for whole, llvm, name in sorted(rows, reverse=True)[:15]:
        print(f"  {name:32s} {whole:6.1f} s, LLVM {llvm:5.1f} s")


if __name__ == "__main__":
    main()
