"""Agent-steps per second, learning included, on each engine: the same as ``rvq bench``.

    python benchmarks/throughput.py            # a table
    python benchmarks/throughput.py --json     # the same numbers as JSON (keys: rvq.bench)
    python benchmarks/throughput.py --quick    # smaller budgets, for a smoke test
    python benchmarks/throughput.py --task bar # one task's rows

What each row times, and the JSON keys, are documented in rvq.bench's docstring.
"""

import sys

from rvq.cli.main import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
