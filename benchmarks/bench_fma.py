"""What the compiled loops give up by fusing no multiply-adds, and what fusing them would change.

The loops of :mod:`pelican_pin._numba` are compiled with no fast-math licence, so they give the
numpy path's bits on every CPU. This script compiles a second set with ``fastmath={"contract"}``
(LLVM may then evaluate ``a * b + c`` as one fused multiply-add), in a new process on an empty
numba cache so that the shipped cache is never touched, and measures both on the same states:
ns per state at N = 1e5 (best of 5, results written into ``out=``); then, for the fused set,
how many states of 4,000 differ from the numpy path's bits, and how many differ between one
state alone and the same state inside the batch (the loop's vectorised body against its
scalar remainder: LLVM chooses per copy which product of ``a * b + c * d`` to fuse). It
measures; it asserts nothing.

    python benchmarks/bench_fma.py
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

NAMES = ("torque", "inertia", "forward_dynamics", "state_derivative", "forward_dynamics_dv",
         "state_derivative_dx", "regressor")  # fmt: skip

MEASURE = """\
import sys, time
import numpy as np
import pelican_pin._numba as N
if sys.argv[1] == "contract":
    _njit = N.njit
    N.njit = lambda fn, sig, **o: _njit(fn, sig, fastmath={"contract"}, **o)
from pelican_pin import analytic as A
from pelican_pin.quantities import FACE_QUANTITIES as Q

rng = np.random.default_rng(5)
def states(n, kinds):
    lim = {"q": 3.1, "dq": 6.0, "ddq": 20.0, "tau": 50.0, "x": 3.1}
    return [rng.uniform(-lim[k], lim[k], (n, 4 if k == "x" else 2)) for k in kinds]

for name in %(names)r:
    A.precompile(name)
    fn, qty = getattr(A, name), Q[name]
    n = 100_000
    args = states(n, qty.args)
    out = np.empty((n, *qty.shape))
    fn(*args, out=out)
    best = []
    for _ in range(5):
        t = time.perf_counter(); fn(*args, out=out); best.append(time.perf_counter() - t)
    small = states(4000, qty.args)
    batch = fn(*small)
    ref = fn(*small, backend="numpy")
    off_numpy = int((batch != ref).reshape(4000, -1).any(axis=1).sum())
    alone = np.stack([fn(*[a[i] for a in small]) for i in range(4000)])
    off_alone = int((alone != batch).reshape(4000, -1).any(axis=1).sum())
    print(name, min(best) / n * 1e9, off_numpy, off_alone)
"""


def measure(kind: str, cache: str | None) -> dict[str, tuple[float, int, int]]:
    env = dict(os.environ, **({"NUMBA_CACHE_DIR": cache} if cache else {}))
    res = subprocess.run(
        [sys.executable, "-c", MEASURE % {"names": NAMES}, kind],
        capture_output=True, text=True, env=env, check=True,
    )  # fmt: skip
    rows = [line.split() for line in res.stdout.splitlines()]
    return {r[0]: (float(r[1]), int(r[2]), int(r[3])) for r in rows}


def main() -> int:
    shipped = measure("shipped", None)
    with tempfile.TemporaryDirectory() as cache:
        fused = measure("contract", cache)
    print("ns/state at N = 1e5; states of 4000 whose bits differ (fused loops only)")
    head = (f"{'quantity':22s} {'shipped':>8s} {'fused':>8s} {'speed-up':>9s} "
            f"{'vs numpy':>9s} {'alone vs batch':>15s}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for name in NAMES:
        (a, a_np, a_one), (b, b_np, b_one) = shipped[name], fused[name]
        print(f"{name:22s} {a:8.2f} {b:8.2f} {a / b:8.2f}x {b_np:9d} {b_one:15d}")
        if a_np or a_one:
            print(f"  (the shipped loops differ too: {a_np} from numpy, {a_one} alone)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
