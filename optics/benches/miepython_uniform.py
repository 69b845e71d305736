"""The uniform-radius average miepython users write, timed, for benches/builder.rs.

Reads the request JSON of tests/builder_vs_brute_force.py (argv[1]) and writes (argv[2])
{"p11": [...], "seconds": s, "miepython": version}: the midpoint rule with `radii` uniform radii,
computed by that script's `average` (one thread), and the time it took after a warm-up sphere
(numba's compilation is not counted). miepython 3 compiles with numba only when
MIEPYTHON_USE_JIT=1, which this script sets unless the caller chose otherwise.
"""

import json
import os
import sys
import time

os.environ.setdefault("MIEPYTHON_USE_JIT", "1")
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from builder_vs_brute_force import average, miepython  # noqa: E402


def main():
    with open(sys.argv[1]) as f:
        req = json.load(f)
    warm = dict(req, radii=2)
    average(warm, 2)
    t = time.perf_counter()
    p11, _ = average(req, req["radii"])
    seconds = time.perf_counter() - t
    with open(sys.argv[2], "w") as f:
        json.dump(
            {
                "p11": p11,
                "seconds": seconds,
                "miepython": miepython.__version__,
                "jit": miepython.USE_JIT,
            },
            f,
        )


if __name__ == "__main__":
    main()
