"""A batch of closed-loop simulations: the analytic face against Pinocchio's ``aba``.

1,000 runs of 10 s at 1 kHz (RK4, PD + gravity compensation, chapter 7) from seeded random
starts. The analytic face integrates the whole batch at once: each RK4 stage is one compiled
pass over the batch with the controller's law (:mod:`pelican_pin._laws`) inside; the
``pinocchio`` face calls ``pinocchio.aba`` per state in a Python loop, with the same
controller evaluated in Python (its gravity term from the analytic face).

The ``aba`` run of the full batch (4e7 ``aba`` calls) takes minutes, so by default it is timed
on the first ``--aba-steps`` steps and extrapolated linearly (the cost per step is constant:
same batch, same work per step); ``--full`` runs it to the end. Figures are from one run.

    python benchmarks/bench_sim.py [--batch 1000] [--t-final 10] [--aba-steps 200] [--full]
"""

from __future__ import annotations

import argparse
import math
import time
import timeit
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import pelican_pin
from pelican_pin import analytic, pin_face, sim
from pelican_pin.control import PDGravity

KP, KV = (30.0, 30.0), (7.0, 3.0)
QD = np.array([math.pi / 10, math.pi / 30])


def aba_loop(
    model: pin.Model, data: pin.Data, q: np.ndarray, dq: np.ndarray, tau: np.ndarray
) -> np.ndarray:
    """What the pinocchio face does per RK4 stage: ``aba`` state by state."""
    out = np.empty_like(q)
    for i in range(q.shape[0]):
        out[i] = pin.aba(model, data, q[i], dq[i], tau[i])
    return out


def per_call(fn: Callable[[], object], number: int) -> float:
    """Best of 3 timings of ``fn()``, seconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=3)) / number


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--t-final", type=float, default=10.0, help="simulated time, s")
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--aba-steps", type=int, default=200, help="steps timed for the aba run")
    ap.add_argument("--full", action="store_true", help="run the pinocchio face to the end")
    args = ap.parse_args()

    rng = np.random.default_rng(2026)
    q0 = QD + rng.uniform(-0.4, 0.4, (args.batch, 2))
    dq0 = rng.uniform(-1.0, 1.0, (args.batch, 2))
    ctrl = PDGravity(KP, KV, QD)
    steps = math.ceil(args.t_final / args.dt - 1e-9)
    state_steps = args.batch * steps
    print(f"batch {args.batch} x {steps} RK4 steps of {args.dt:g} s ({args.t_final:g} s simulated)")

    # --- per-call costs at the batch size (what one RK4 stage pays) -------------------------
    q, dq = q0.copy(), dq0.copy()
    tau = ctrl.evaluate(0.0, q, dq)
    model = pelican_pin.default_model()
    data = model.createData()
    t_fd_batch = per_call(lambda: analytic.forward_dynamics(q, dq, tau), 200)
    t_fd_one = per_call(lambda: analytic.forward_dynamics(q[0], dq[0], tau[0]), 2000)
    t_ctrl = per_call(lambda: ctrl.evaluate(0.0, q, dq), 200)
    q1, v1, u1 = q[0].copy(), dq[0].copy(), tau[0].copy()
    t_aba = per_call(lambda: pin.aba(model, data, q1, v1, u1), 20000)
    t_aba_loop = per_call(lambda: aba_loop(model, data, q, dq, tau), 5)
    t_pin_face = per_call(lambda: pin_face.forward_dynamics(q, dq, tau), 5)
    print("\nper call (best of 3):")
    print(f"  analytic.forward_dynamics, batch {args.batch}: {t_fd_batch * 1e6:9.1f} us "
          f"({t_fd_batch / args.batch * 1e9:.0f} ns per state)")  # fmt: skip
    print(f"  analytic.forward_dynamics, one state:  {t_fd_one * 1e6:9.1f} us "
          "(all of it per-call overhead: validation, small-array numpy)")  # fmt: skip
    print(f"  controller (PD + g(q)), batch {args.batch}:     {t_ctrl * 1e6:9.1f} us")
    print(f"  pinocchio.aba, one state:              {t_aba * 1e6:9.2f} us")
    print(f"  aba loop over the batch:               {t_aba_loop * 1e6:9.1f} us "
          f"({t_aba_loop / args.batch * 1e6:.2f} us per state, "
          f"{(t_aba_loop / args.batch - t_aba) * 1e6:.2f} us of it Python loop and copies)")  # fmt: skip
    print(f"  pin_face.forward_dynamics, batch:      {t_pin_face * 1e6:9.1f} us "
          "(the loop the pinocchio face runs per RK4 stage, behind input checks)")  # fmt: skip

    # --- the analytic face: the whole run -----------------------------------------------------
    # Compile (or load from the disk cache) the fused passes first, so that the run is timed
    # alone: a short run with the threshold lowered takes the same compiled code.
    fuse_at, sim.FUSE_AT = sim.FUSE_AT, 0
    t0 = time.perf_counter()
    sim.simulate(ctrl, q0[:2], dq0[:2], 10 * args.dt, dt=args.dt)
    sim.FUSE_AT = fuse_at
    print(f"\ncompiling (or loading) the fused RK4 passes: {time.perf_counter() - t0:.2f} s")

    t0 = time.perf_counter()
    res_a = sim.simulate(ctrl, q0, dq0, args.t_final, dt=args.dt, record_every=max(1, steps // 10))
    t_analytic = time.perf_counter() - t0
    err = np.abs(QD - res_a.q[-1]).max()
    print(f"analytic face:    {t_analytic:8.2f} s for the full run, "
          f"{state_steps / t_analytic:12.4g} state-steps/s; final max |q~| = {err:.1e} rad")  # fmt: skip

    # --- the pinocchio face: the first aba-steps steps (or all), extrapolated --------------------
    n_aba = steps if args.full else min(steps, args.aba_steps)
    t0 = time.perf_counter()
    res_p = sim.simulate(ctrl, q0, dq0, n_aba * args.dt, dt=args.dt, face="pinocchio")
    t_part = time.perf_counter() - t0
    t_pin = t_part * steps / n_aba
    how = "measured" if n_aba == steps else f"{t_part:.2f} s for {n_aba} steps, extrapolated"
    print(f"pinocchio face:   {t_pin:8.2f} s for the full run ({how}), "
          f"{state_steps / t_pin:12.4g} state-steps/s")  # fmt: skip
    # the same states at the same times: the two faces agree
    res_check = sim.simulate(ctrl, q0, dq0, n_aba * args.dt, dt=args.dt)
    print(f"  agreement after {n_aba} steps: max |q_analytic - q_aba| = "
          f"{np.abs(res_check.q[-1] - res_p.q[-1]).max():.1e} rad")  # fmt: skip

    ratio = t_pin / t_analytic
    verdict = "meets" if ratio >= 40.0 else "MISSES"
    print(f"\nanalytic is {ratio:.1f}x faster than aba ({verdict} the >= 40x target)")
    stage = 4 * (t_fd_batch + t_ctrl)
    print(f"  per RK4 step: 4 stages x ({t_fd_batch * 1e6:.0f} us dynamics + {t_ctrl * 1e6:.0f} us "
          f"controller) = {stage * 1e3:.2f} ms predicted, "
          f"{t_analytic / steps * 1e3:.2f} ms measured")  # fmt: skip


if __name__ == "__main__":
    main()
