"""The controllers on the analytic face: their laws (``pelican_pin._laws``) evaluated in numpy.

Prints, for each controller of chapters 6-11, the cost of one ``evaluate`` call at one state
``(2,)`` and per state on batches of 1e3 and 1e5; then a one-state closed loop (2 s at 1 kHz,
RK4; one state runs in Python between the compiled model calls) with the controller's share of
it; then the numpy path's overhead per call counted in states, next to the engine's
``CALL_COST`` (how many one-state calls ``backend="auto"`` makes before it compiles).
Everything runs after ``analytic.precompile()``, best of 5. It measures; it asserts nothing.
"""

from __future__ import annotations

import time
import timeit
from functools import partial

import numpy as np

from pelican_pin import _engine, analytic, sim
from pelican_pin.control import PD, PID, ComputedTorque, PDDesiredGravity, PDGravity, PDPlus

KP = np.array([[40.0, 5.0], [5.0, 30.0]])
KV = np.array([[7.0, 1.0], [1.0, 3.0]])
KI = np.diag([70.0, 100.0])
QD = [0.5, 0.3]


def best(number: int, f, *args, **kwargs) -> float:
    """Seconds per call of ``f(*args, **kwargs)``, best of 5 repeats of ``number`` calls."""
    return min(timeit.repeat(partial(f, *args, **kwargs), number=number, repeat=5)) / number


def controllers():
    return {
        "PD": PD(KP, KV, QD),
        "PDGravity": PDGravity(KP, KV, QD),
        "PDDesiredGravity": PDDesiredGravity(KP, KV, QD),
        "PID": PID(KP, KV, KI, QD),
        "PDPlus": PDPlus(KP, KV),
        "ComputedTorque": ComputedTorque(KP, KV),
    }


def evaluate_table(rng: np.random.Generator) -> None:
    print("controller          one state   per state, N=1e3   per state, N=1e5")
    for name, ctrl in controllers().items():
        cells = []
        for n in (None, 1000, 100_000):
            shape = (2,) if n is None else (n, 2)
            q, dq, z = (rng.uniform(-2.0, 2.0, shape) for _ in range(3))
            ctrl.evaluate(0.1, q, dq, z)
            seconds = best(2000 if n is None else 20, ctrl.evaluate, 0.1, q, dq, z)
            cells.append(
                f"{seconds * 1e6:7.1f} us" if n is None else f"{seconds / n * 1e9:9.1f} ns"
            )
        print(f"{name:18s} {cells[0]:>11s} {cells[1]:>18s} {cells[2]:>18s}")


def one_state_loop() -> None:
    print("\none state, 2 s at 1 kHz, RK4 (2000 steps, 8000 controller calls):")
    for name in ("PDGravity", "ComputedTorque"):
        ctrl = controllers()[name]
        q0, dq0 = np.zeros(2), np.zeros(2)
        sim.simulate(ctrl, q0, dq0, t_final=0.1, dt=1e-3)
        runs = []
        for _ in range(3):
            start = time.perf_counter()
            sim.simulate(ctrl, q0, dq0, t_final=2.0, dt=1e-3)
            runs.append(time.perf_counter() - start)
        total = min(runs)
        q, dq = np.array([0.2, 0.1]), np.array([0.3, -0.2])
        share = 8000 * best(2000, ctrl.evaluate, 0.1, q, dq) / total
        print(f"  {name:16s} {total * 1e3:6.0f} ms, {total / 2000 * 1e6:5.0f} us per step; "
              f"the controller ~{share:.0%} of it")  # fmt: skip


def call_overhead(rng: np.random.Generator) -> None:
    print(f"\nnumpy path, one call's overhead in states (the engine counts CALL_COST = "
          f"{_engine.CALL_COST}):")  # fmt: skip
    n = _engine.NUMPY_BLOCK
    for name, kinds in (("gravity", 1), ("forward_dynamics", 3)):
        f = getattr(analytic, name)
        one = [rng.uniform(-2.0, 2.0, 2) for _ in range(kinds)]
        many = [rng.uniform(-2.0, 2.0, (n, 2)) for _ in range(kinds)]
        single = best(2000, f, *one, backend="numpy")
        per_state = best(50, f, *many, backend="numpy") / n
        print(f"  {name:16s} one state {single * 1e6:6.1f} us, {per_state * 1e9:5.0f} ns per "
              f"state at N={n}: a call costs ~{single / per_state:4.0f} states")  # fmt: skip


def main() -> None:
    analytic.precompile()
    rng = np.random.default_rng(5)
    evaluate_table(rng)
    one_state_loop()
    call_overhead(rng)


if __name__ == "__main__":
    main()
