"""Batched evaluation of the analytic face against Pinocchio and the memory floor, in one run.

Prints one table, operation x N: ns per state, states per second, and how many times faster
than a Python loop of per-call ``pin.rnea`` (x rnea), than ``pin.rneaInParallel`` with one
thread (x rneaPar) and than a Python loop of the Pinocchio call computing the same quantity
(x pin same: crba, computeCoriolisMatrix, ...), and the ratio to the memory floor (x floor).
Then: the flatness of the per-state cost, the plain numpy closed form for comparison, the
single-state call overhead, the numba backend (same columns), the speed-up of ``workers=2``,
the peak memory at N = 1e7, the import time and the time of ``pelican-pin verify``.

Absolute times on a shared machine drift from run to run; the ratios are measured within this
one run, each figure being the best of several repetitions. ``make bench`` runs it (about a
minute).

Two floors, both measured at the same N right next to the row:

- ``x floor``: the time numpy needs to stream the operation's own inputs and output once with a
  chain of ``np.add(..., out=...)`` over those very arrays (for ``torque``:
  ``np.add(q, dq, out=tau); np.add(tau, ddq, out=tau)``; see :func:`chain`);
- ``x bytes``: a stricter one, ``(bytes read + bytes written) / bandwidth``, the bandwidth being
  that of a single ``np.add(a, b, out=c)`` over float64 arrays of 2N entries (64 bytes per state
  for ``torque``; at N = 1e6 this smaller working set still half fits in the L3 cache).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
import tracemalloc
from datetime import datetime, timezone

import numpy as np

import pelican_pin
from pelican_pin import analytic as A  # noqa: N812

OPS = {  # name: (argument kinds, output entries per state, matching Pinocchio call)
    "torque": (("q", "dq", "ddq"), 2, "rnea"),
    "inertia": (("q",), 4, "crba"),
    "coriolis": (("q", "dq"), 4, "computeCoriolisMatrix"),
    "gravity": (("q",), 2, "computeGeneralizedGravity"),
    "forward_dynamics": (("q", "dq", "tau"), 2, "aba"),
    "fk": (("q",), 2, "framesForwardKinematics"),
    "jacobian": (("q",), 4, "computeFrameJacobian"),
}
SIZES = (1_000, 10_000, 100_000, 1_000_000)
BIG = 10_000_000
BIG_OPS = ("torque", "inertia", "fk")


def best(fn, min_time: float = 0.03, repeat: int = 5) -> float:
    """Seconds per call of ``fn``: best of ``repeat`` runs of at least ``min_time`` each."""
    fn()
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt >= min_time:
            break
        n *= 2 if dt < min_time / 4 else 4
    times = [dt / n]
    for _ in range(repeat - 1):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        times.append((time.perf_counter() - t0) / n)
    return min(times)


def states(n: int, rng) -> dict[str, np.ndarray]:
    return {
        "q": rng.uniform(-np.pi, np.pi, (n, 2)),
        "dq": rng.uniform(-3.0, 3.0, (n, 2)),
        "ddq": rng.uniform(-30.0, 30.0, (n, 2)),
        "tau": rng.uniform(-15.0, 15.0, (n, 2)),
    }


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        import numba

        nb = numba.__version__
    except ImportError:
        nb = "not installed"
    import pinocchio as pin

    return (
        f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC; {os.cpu_count()} CPUs ({cpu}); "
        f"Python {platform.python_version()}, numpy {np.__version__}, pin {pin.__version__}, "
        f"numba {nb}"
    )


def chain(args: list[np.ndarray], out: np.ndarray):
    """A chain of ``np.add(..., out=...)`` reading each argument once and writing ``out``.

    Three arguments of 2 entries per state into 2 (torque, forward_dynamics): the first two
    added into ``out``, then the third added to it. One argument into 2 (fk, gravity): added to
    zero. Into 4 entries per state (inertia, jacobian, coriolis): the two contiguous halves of
    ``out`` written from the argument(s), so one argument is read twice.
    """
    flat = out.reshape(-1)
    half = flat.size // 2
    lo, hi = flat[:half], flat[half:]
    zero = np.zeros(())
    if len(args) == 3:
        a, b, c = args
        return lambda: (np.add(a, b, out=out), np.add(out, c, out=out))
    if flat.size == args[0].size:
        (a,) = args
        return lambda: np.add(a, zero, out=out)
    a = args[0].reshape(-1)
    b = args[-1].reshape(-1)
    return lambda: (np.add(a, zero, out=lo), np.add(b, zero, out=hi))


def floors(args: list[np.ndarray], out: np.ndarray) -> tuple[float, float]:
    """ns per state of the chain floor and of the byte floor (see the module docstring)."""
    n = args[0].shape[0]
    chained = best(chain(args, out)) / n * 1e9
    nbytes = sum(a[0].nbytes for a in args) + out[0].nbytes
    return chained, nbytes / bandwidth(n) * 1e9


def bandwidth(n: int) -> float:
    """Bytes per second of ``np.add`` over three float64 arrays of 2n entries."""
    a, b, c = np.ones(2 * n), np.ones(2 * n), np.empty(2 * n)
    return 3 * a.nbytes / best(lambda: np.add(a, b, out=c))


class Pinocchio:
    """The references, re-measured next to every row so that a ratio compares two figures
    taken at the same moment (a neighbour's load changes within seconds on a shared machine)."""

    def __init__(self, rng) -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = model = pelican_pin.load_model()
        self.data = data = model.createData()
        tip = model.getFrameId("tip")
        self.n = 1000
        s = states(self.n, rng)
        q, v, a = s["q"], s["dq"], s["ddq"]
        self.calls = {
            "rnea": lambda i: pin.rnea(model, data, q[i], v[i], a[i]),
            "crba": lambda i: pin.crba(model, data, q[i]),
            "computeCoriolisMatrix": lambda i: pin.computeCoriolisMatrix(model, data, q[i], v[i]),
            "computeGeneralizedGravity": lambda i: pin.computeGeneralizedGravity(model, data, q[i]),
            "aba": lambda i: pin.aba(model, data, q[i], v[i], a[i]),
            "framesForwardKinematics": lambda i: pin.framesForwardKinematics(model, data, q[i]),
            "computeFrameJacobian": lambda i: pin.computeFrameJacobian(
                model, data, q[i], tip, pin.LOCAL_WORLD_ALIGNED
            ),
        }
        m = 20_000
        s = states(m, rng)
        self.m = m
        self.cols = [np.asfortranarray(s[k].T) for k in ("q", "dq", "ddq")]
        self.tau = np.zeros((2, m), order="F")
        self.pool = pin.ModelPool(model, 1)
        self.seen: dict[str, list[float]] = {}

    def per_call(self, name: str) -> float:
        """ns per state of a Python loop of ``name`` over ``n`` states."""
        call, n = self.calls[name], self.n

        def run():
            for i in range(n):
                call(i)

        ns = best(run, 0.01, 3) / n * 1e9
        self.seen.setdefault(name, []).append(ns)
        return ns

    def parallel(self) -> float:
        """ns per state of ``rneaInParallel`` with one thread."""
        args = (1, self.pool, *self.cols, self.tau)
        ns = best(lambda: self.pin.rneaInParallel(*args), 0.01, 3) / self.m * 1e9
        self.seen.setdefault("rneaInParallel", []).append(ns)
        return ns

    def summary(self) -> str:
        return ", ".join(f"{k} {min(v):.0f}" for k, v in self.seen.items())


def table(rng, ref: Pinocchio) -> dict:
    header = (
        f"{'operation':17s} {'N':>9s} {'ns/state':>9s} {'states/s':>10s} "
        f"{'x rnea':>7s} {'x rneaPar':>9s} {'x floor':>8s} {'x bytes':>8s} {'x pin same':>10s}"
    )
    print(header)
    print("-" * len(header))
    found: dict = {}
    for name, (kinds, nout, pin_name) in OPS.items():
        fn = getattr(A, name)
        same = ref.per_call(pin_name)
        for n in (*SIZES, BIG) if name in BIG_OPS else SIZES:
            s = states(n, rng)
            args = [s[k] for k in kinds]
            out = np.empty((n, 2, 2) if nout == 4 else (n, 2))
            rnea, parallel = ref.per_call("rnea"), ref.parallel()
            ns = best(lambda fn=fn, args=args, out=out: fn(*args, out=out)) / n * 1e9
            floor, byte_floor = floors(args, out)
            found[(name, n)] = ns
            found[("refs", name, n)] = rnea, parallel
            found[("floor", name, n)] = floor
            print(
                f"{name:17s} {n:9.0e} {ns:9.2f} {1e9 / ns:10.3g} {rnea / ns:7.1f} "
                f"{parallel / ns:9.1f} {ns / floor:8.2f} {ns / byte_floor:8.2f} {same / ns:10.1f}"
            )
            del s, args, out
    return found


def plain_torque(q, dq, ddq, p=pelican_pin.PELICAN):
    """The straightforward vectorised closed form of τ (no checks): the baseline to beat."""
    c2, s2 = np.cos(q[..., 1]), np.sin(q[..., 1])
    h = p.m2 * p.l1 * p.lc2 * s2
    m11 = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2 + 2 * p.l1 * p.lc2 * c2) + p.I1 + p.I2
    m12 = p.m2 * (p.lc2**2 + p.l1 * p.lc2 * c2) + p.I2
    m22 = p.m2 * p.lc2**2 + p.I2
    g12 = p.m2 * p.lc2 * p.g * np.sin(q[..., 0] + q[..., 1])
    g1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * np.sin(q[..., 0]) + g12
    w1, w2, a1, a2 = dq[..., 0], dq[..., 1], ddq[..., 0], ddq[..., 1]
    t1 = m11 * a1 + m12 * a2 - h * (2 * w1 * w2 + w2**2) + g1
    t2 = m12 * a1 + m22 * a2 + h * w1**2 + g12
    return np.stack([t1, t2], -1)


def baseline(rng, found: dict) -> None:
    line = []
    for n in SIZES:
        s = states(n, rng)
        ns = best(lambda s=s: plain_torque(s["q"], s["dq"], s["ddq"])) / n * 1e9
        line.append(f"N = {n:.0e}: {ns:.1f} ({ns / found[('torque', n)]:.1f}x slower)")
    print("plain numpy closed form of torque, ns/state: " + "; ".join(line))


def per_call_us(fn, args) -> float:
    return best(lambda: fn(*args), min_time=0.02) * 1e6


def single_state(rng) -> None:
    s = states(1, rng)
    one = {k: v[0] for k, v in s.items()}
    x = np.concatenate([one["q"], one["dq"]])
    calls = {name: [one[k] for k in kinds] for name, (kinds, _, _) in OPS.items()}
    calls["state_derivative"] = [x, one["tau"]]
    calls["potential_energy"] = [one["q"]]
    line = ", ".join(
        f"{name} {per_call_us(getattr(A, name), args):.1f}" for name, args in calls.items()
    )
    print(f"single state, numpy backend, us per call: {line}")


def workers(rng) -> None:
    for backend, n in (("numpy", 1_000_000), ("numpy", BIG), ("numba", 1_000_000), ("numba", BIG)):
        s = states(n, rng)
        args = [s["q"], s["dq"], s["ddq"]]
        out = np.empty((n, 2))
        times: dict[int, list[float]] = {1: [], 2: []}
        for _ in range(3):  # interleaved, so that a busy neighbour hits both alike
            for w in (1, 2):
                kw = {"out": out, "backend": backend, "workers": w}
                times[w].append(best(lambda a=args, kw=kw: A.torque(*a, **kw), 0.1, 2))
        t1, t2 = min(times[1]), min(times[2])
        floor = best(chain(args, out)) / n
        print(
            f"workers=2, torque, {backend}, N = {n:.0e}: {t1 / n * 1e9:.2f} -> "
            f"{t2 / n * 1e9:.2f} ns/state, speed-up {t1 / t2:.2f}x (2 CPUs shared with others); "
            f"x floor {t1 / n / floor:.2f} -> {t2 / n / floor:.2f}"
        )
        del s, args, out


def numba_backend(rng, numpy_ns: dict, ref: Pinocchio) -> None:
    try:
        import numba  # noqa: F401
    except ImportError:
        print("numba backend: numba not installed (the optional extra 'fast'); skipped")
        return
    t0 = time.perf_counter()
    A.torque([0.1, 0.2], [0.0, 0.0], [0.0, 0.0], backend="numba")
    first = time.perf_counter() - t0
    print(
        f"numba backend (the optional extra 'fast'): first call {first:.2f} s (import numba, "
        "load the loop from the disk cache or compile it); same columns, x numpy = numpy / numba"
    )
    flat: list[float] = []
    for name, (kinds, nout, _) in OPS.items():
        sizes = (*SIZES, BIG) if name == "torque" else (1_000_000,)
        fn = getattr(A, name)
        for n in sizes:
            s = states(n, rng)
            args = [s[k] for k in kinds]
            out = np.empty((n, 2, 2) if nout == 4 else (n, 2))
            rnea, parallel = ref.per_call("rnea"), ref.parallel()
            ns = best(lambda fn=fn, a=args, o=out: fn(*a, out=o, backend="numba")) / n * 1e9
            floor, byte_floor = floors(args, out)
            np_ns = numpy_ns.get((name, n), float("nan"))
            if name == "torque":
                flat.append(ns)
            print(
                f"{name:17s} {n:9.0e} {ns:9.2f} {1e9 / ns:10.3g} {rnea / ns:7.1f} "
                f"{parallel / ns:9.1f} {ns / floor:8.2f} {ns / byte_floor:8.2f}  "
                f"x numpy {np_ns / ns:4.1f}"
            )
            del s, args, out
    print(f"numba torque ns/state from N = 1e3 to 1e7: max/min = {max(flat) / min(flat):.2f}")


def peak_memory(rng) -> None:
    from pelican_pin import _engine

    s = states(BIG, rng)
    args = [s["q"], s["dq"], s["ddq"]]
    tracemalloc.start()
    A.torque(*[a[:10] for a in args])
    first = tracemalloc.get_traced_memory()[1]  # this thread's scratch space, if not yet made
    tracemalloc.stop()
    ws = _engine._workspace(_engine.BLOCK)
    scratch = sum(b.nbytes for b in ws._bufs.values())
    inputs = sum(a.nbytes for a in args)
    tracemalloc.start()
    res = A.torque(*args)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    out = np.empty_like(res)
    tracemalloc.start()
    A.torque(*args, out=out)
    peak_out = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    mb = 1e6
    print(
        f"peak memory, torque at N = 1e7 (tracemalloc): inputs {inputs / mb:.0f} MB (not "
        f"counted), output {res.nbytes / mb:.0f} MB; peak during the call {peak / mb:.1f} MB "
        f"(output + {(peak - res.nbytes) / mb:.2f} MB); with out=: {peak_out / mb:.2f} MB; "
        f"the per-thread scratch space, allocated once and reused, holds {scratch / mb:.1f} MB "
        f"after every operation of this benchmark ({first / mb:.2f} MB more on this first call)"
    )


def imports() -> None:
    code = (
        "import time; t = time.perf_counter(); import pelican_pin; print(time.perf_counter() - t)"
    )
    wall = min(
        float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout)
        for _ in range(5)
    )
    res = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import pelican_pin"],
        capture_output=True,
        text=True,
    )
    cumulative = 0
    for line in res.stderr.splitlines():
        parts = line.split("|")
        if len(parts) == 3 and parts[2].strip() == "pelican_pin":
            cumulative = int(parts[1])
    check = (
        "import sys, pelican_pin; "
        "print(','.join(m for m in ('numba', 'meshcat', 'matplotlib', 'scipy', 'pinocchio') "
        "if m in sys.modules) or 'none')"
    )
    heavy = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True)
    print(
        f"import pelican_pin: {wall * 1e3:.0f} ms (best of 5; -X importtime cumulative "
        f"{cumulative / 1e3:.0f} ms); heavy modules imported: {heavy.stdout.strip()}"
    )
    t0 = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "pelican_pin", "verify"], capture_output=True, text=True
    )
    print(f"pelican-pin verify: {time.perf_counter() - t0:.1f} s wall, exit code {run.returncode}")


def main() -> int:
    rng = np.random.default_rng(2026)
    print(f"bench_batch: {machine()}")
    ref = Pinocchio(rng)
    print()
    found = table(rng, ref)
    flat = [found[("torque", n)] for n in (*SIZES, BIG)]
    print(f"torque ns/state from N = 1e3 to 1e7: max/min = {max(flat) / min(flat):.2f}")
    flat = flat[1:]
    print(f"torque ns/state from N = 1e4 to 1e7: max/min = {max(flat) / min(flat):.2f}")
    baseline(rng, found)
    print()
    single_state(rng)
    numba_backend(rng, found, ref)
    print()
    workers(rng)
    peak_memory(rng)
    imports()
    print(f"Pinocchio references, best over the run, ns per state: {ref.summary()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
