"""When ``sim.simulate`` takes the compiled RK4 passes: the numpy step against the fused one.

For PD + gravity compensation (chapter 7) on batches of 1 to 10,000 states: the time per RK4
step of the numpy path and of the compiled passes (each best of 3, after both have run once),
and their ratio. One state's numpy step is its fixed cost; the growth from one state to
10,000 its cost per state; their quotient is the fixed cost counted in states, next to
``sim.STEP_COST``. Then what the threshold ``sim.FUSE_AT`` picks for each batch (the first
fused step count, and the numpy time up to it), the passes' cost in a new process: first
compile on an empty numba cache and load from the disk cache, and one state over 999 s, the
run the count of state-steps alone left on numpy. It measures; it asserts nothing.

    python benchmarks/bench_fuse.py
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from pelican_pin import sim
from pelican_pin.control import PDGravity

CTRL = PDGravity(30.0, [7.0, 3.0], [0.3, 0.1])
BATCHES = (1, 10, 100, 1000, 10000)
DT = 1e-3

FIRST_RUN = """\
import time
t0 = time.perf_counter()
from pelican_pin import sim
from pelican_pin.control import PDGravity
sim.FUSE_AT = 0
sim.simulate(PDGravity(30.0, [7.0, 3.0], [0.3, 0.1]), [0.0, 0.0], [0.0, 0.0], 0.01)
print(time.perf_counter() - t0)
"""


def per_step(batch: int, steps: int, fuse: bool) -> float:
    """Seconds per RK4 step of ``steps`` steps of ``batch`` states, best of 3."""
    rng = np.random.default_rng(7)
    shape = (batch, 2) if batch > 1 else (2,)
    q0, dq0 = rng.uniform(-1, 1, shape), rng.uniform(-1, 1, shape)
    saved = sim.FUSE_AT
    sim.FUSE_AT = 0 if fuse else 10**18
    try:
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            sim.simulate(CTRL, q0, dq0, steps * DT, dt=DT, record_every=steps)
            times.append(time.perf_counter() - t0)
    finally:
        sim.FUSE_AT = saved
    return min(times) / steps


def first_fused(batch: int) -> int:
    """The fewest steps that ``simulate`` runs on the compiled passes for ``batch`` states."""
    return math.ceil(sim.FUSE_AT / (batch + sim.STEP_COST))


def new_process(cache: str) -> float:
    """Seconds of one short fused run in a new process on the numba cache ``cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    out = subprocess.run(
        [sys.executable, "-c", FIRST_RUN], env=env, capture_output=True, text=True, check=True
    )
    return float(out.stdout)


def main() -> None:
    per_step(1, 20, True)  # compile or load the passes, and warm the numpy path
    per_step(1, 2000, False)
    print(f"PD + gravity compensation, RK4 at dt = {DT:g} s; seconds per step, best of 3\n")
    print(f"{'batch':>6} {'steps':>6} {'numpy us':>10} {'fused us':>10} {'numpy/fused':>12}")
    rows = []
    for batch in BATCHES:
        steps = max(50, min(2000, 2_000_000 // batch))
        numpy_s, fused_s = per_step(batch, steps, False), per_step(batch, steps, True)
        rows.append((batch, numpy_s, fused_s))
        print(f"{batch:6d} {steps:6d} {numpy_s * 1e6:10.1f} {fused_s * 1e6:10.1f} "
              f"{numpy_s / fused_s:12.1f}")  # fmt: skip
    # the fixed cost: one state's step (its arithmetic is a ten-thousandth of the largest's);
    # the cost per state: from one state to the largest batch
    fixed = rows[0][1]
    slope = (rows[-1][1] - rows[0][1]) / (rows[-1][0] - rows[0][0])
    print(f"\nnumpy step: {fixed * 1e6:.0f} us fixed + {slope * 1e9:.0f} ns per state, so its "
          f"fixed cost is worth {fixed / slope:.0f} states (sim.STEP_COST = {sim.STEP_COST})")  # fmt: skip

    print(f"\nsim.FUSE_AT = {sim.FUSE_AT:,} state-steps, a step counting its batch + "
          f"{sim.STEP_COST} states:")  # fmt: skip
    for batch, numpy_s, fused_s in rows:
        n = first_fused(batch)
        print(f"  batch {batch:6d}: fused from {n:6d} steps ({n * DT:g} s simulated), where "
              f"numpy takes {n * numpy_s:5.2f} s and the passes {n * fused_s:5.2f} s")  # fmt: skip

    with tempfile.TemporaryDirectory() as cache:
        cold = new_process(cache)
        warm = new_process(cache)
    print(f"\nthe passes in a new process (import, model, one 10-step run): {cold:.1f} s on an "
          f"empty numba cache, {warm:.2f} s from the disk cache")  # fmt: skip

    numpy_1, fused_1 = rows[0][1], rows[0][2]
    steps = 999_000
    print(f"\none state over 999 s ({steps:,} steps, {steps:,} state-steps): numpy "
          f"{steps * numpy_1:.0f} s, the passes {steps * fused_1:.0f} s "
          f"({numpy_1 / fused_1:.1f}x); fused by default: "
          f"{(1 + sim.STEP_COST) * steps >= sim.FUSE_AT}")  # fmt: skip


if __name__ == "__main__":
    main()
