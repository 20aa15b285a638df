"""Batched evaluation of the analytic face against Pinocchio and the memory floor, in one run.

Prints one table, operation x N, for the default path (``backend="auto"``, the compiled loops
after :func:`pelican_pin.analytic.precompile`): ns per state, states per second, and how many
times faster than a Python loop of per-call ``pin.rnea`` (x rnea), than ``pin.rneaInParallel``
with one thread (x rneaPar) and than a Python loop of the Pinocchio call computing the same
quantity (x pin same: crba, computeCoriolisMatrix, ...), and the ratio to the memory floor
(x floor). Then: the flatness of the per-state cost, the no-compile numpy path and the plain
numpy closed form for comparison, the single-state call against one ``pin.rnea`` call, the
speed-up of ``workers=2``, the cold-cache compile cost of each quantity and the first and
second ``pelican-pin verify`` on an empty cache, the peak memory, the import time, and the
targets of the issue with the figures of this run.

Absolute times on a shared machine drift from run to run; the ratios are measured within this
one run, each figure being the best of several repetitions. ``make bench`` runs it.

Two floors, both measured at the same N right next to the row:

- ``x floor``: the time numpy needs to stream the operation's own inputs and output once with a
  chain of ``np.add(..., out=...)`` over those very arrays (for ``torque``:
  ``np.add(q, dq, out=tau); np.add(tau, ddq, out=tau)``; see :func:`chain`);
- ``x bytes``: a stricter one, ``(bytes read + bytes written) / bandwidth``, the bandwidth being
  that of a single ``np.add(a, b, out=c)`` over float64 arrays of 2N entries.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import tempfile
import time
import tracemalloc
from datetime import UTC, datetime

import numpy as np

import pelican_pin
from pelican_pin import analytic as A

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
FLAT = (1_000, 100_000, 10_000_000)  # the flatness sizes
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
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC; {os.cpu_count()} CPUs ({cpu}); "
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


def table(rng, ref: Pinocchio, backend: str = "auto", ops=None, sizes=SIZES) -> dict:
    header = (
        f"{'operation':17s} {'N':>9s} {'ns/state':>9s} {'states/s':>10s} "
        f"{'x rnea':>7s} {'x rneaPar':>9s} {'x floor':>8s} {'x bytes':>8s} {'x pin same':>10s}"
    )
    print(header)
    print("-" * len(header))
    found: dict = {}
    for name, (kinds, nout, pin_name) in OPS.items():
        if ops is not None and name not in ops:
            continue
        fn = getattr(A, name)
        same = ref.per_call(pin_name)
        for n in (*sizes, BIG) if name in BIG_OPS and backend == "auto" else sizes:
            s = states(n, rng)
            args = [s[k] for k in kinds]
            out = np.empty((n, 2, 2) if nout == 4 else (n, 2))
            rnea, parallel = ref.per_call("rnea"), ref.parallel()
            kw = {"out": out, "backend": backend}
            ns = best(lambda fn=fn, args=args, kw=kw: fn(*args, **kw)) / n * 1e9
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


def single_state(rng, ref: Pinocchio) -> dict:
    """One state per call, compiled path (after precompile), against one ``pin.rnea`` call."""
    import pinocchio as pin

    s = states(1, rng)
    one = {k: v[0] for k, v in s.items()}
    x = np.concatenate([one["q"], one["dq"]])
    calls = {name: [one[k] for k in kinds] for name, (kinds, _, _) in OPS.items()}
    calls["state_derivative"] = [x, one["tau"]]
    calls["potential_energy"] = [one["q"]]
    got = {name: per_call_us(getattr(A, name), args) for name, args in calls.items()}
    model, data = ref.model, ref.data
    rnea = per_call_us(pin.rnea, (model, data, one["q"], one["dq"], one["ddq"]))
    numpy = per_call_us(lambda *a: A.torque(*a, backend="numpy"), calls["torque"])
    line = ", ".join(f"{name} {us:.2f}" for name, us in got.items())
    print(f"single state, default (compiled) path, us per call: {line}")
    print(
        f"single state: torque {got['torque']:.2f} us vs one pin.rnea call {rnea:.2f} us: "
        f"{got['torque'] / rnea:.2f}x; the numpy path {numpy:.1f} us"
    )
    return {"torque": got["torque"], "rnea": rnea}


def workers(rng) -> None:
    for backend, n in (("auto", 1_000_000), ("auto", BIG), ("numpy", 1_000_000)):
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


def _fresh_cache_run(code: str, cache: str) -> str:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    return res.stdout


def compile_costs() -> None:
    """Cold-cache compile time of each quantity (each in a new process on an empty cache, numba
    imported first), then the same loads from the warm cache."""
    from pelican_pin.quantities import QUANTITIES

    code = (
        "import time, numba, pelican_pin.analytic as A\n"
        "for name in {names!r}:\n"
        "    t = time.perf_counter(); A.precompile(name); print(name, time.perf_counter() - t)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        cold = _fresh_cache_run(code.format(names=list(QUANTITIES)), cache).split()
        warm = _fresh_cache_run(code.format(names=list(QUANTITIES)), cache).split()
    cold_s = {n: float(t) for n, t in zip(cold[::2], cold[1::2])}
    warm_s = {n: float(t) for n, t in zip(warm[::2], warm[1::2])}
    line = ", ".join(f"{n} {t:.2f}" for n, t in cold_s.items())
    print(f"compile, cold cache, s per quantity (the first pays for shared helpers): {line}")
    print(
        f"compile: all {len(cold_s)} quantities {sum(cold_s.values()):.1f} s cold, "
        f"{sum(warm_s.values()):.2f} s from the disk cache "
        f"(max {max(warm_s.values()) * 1e3:.0f} ms per quantity)"
    )


def verify_times() -> tuple[float, float]:
    """Wall time of ``pelican-pin verify`` on an empty numba cache, then again."""
    times = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for _ in range(2):
            t0 = time.perf_counter()
            run = subprocess.run(
                [sys.executable, "-m", "pelican_pin", "verify"],
                capture_output=True,
                text=True,
                env=env,
            )
            times.append(time.perf_counter() - t0)
            assert run.returncode == 0, run.stderr
    print(
        f"pelican-pin verify on an empty numba cache: first {times[0]:.2f} s, "
        f"second {times[1]:.2f} s wall (nothing is compiled: its batches stay on numpy)"
    )
    return times[0], times[1]


def peak_memory(rng) -> None:
    s = states(BIG, rng)
    args = [s["q"], s["dq"], s["ddq"]]
    inputs = sum(a.nbytes for a in args)
    mb = 1e6
    line = []
    for backend in ("auto", "numpy"):
        tracemalloc.start()
        res = A.torque(*args, backend=backend)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        out = np.empty_like(res)
        tracemalloc.start()
        A.torque(*args, out=out, backend=backend)
        peak_out = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        line.append(
            f"{backend}: output + {(peak - res.nbytes) / mb:.2f} MB, with out= {peak_out / mb:.2f} MB"
        )
        del res, out
    print(
        f"peak memory, torque at N = 1e7 (tracemalloc; inputs {inputs / mb:.0f} MB not counted): "
        + "; ".join(line)
    )


def imports() -> None:
    code = (
        "import time; t = time.perf_counter(); import pelican_pin; print(time.perf_counter() - t)"
    )
    wall = min(
        float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout)
        for _ in range(5)
    )
    check = (
        "import sys, pelican_pin; "
        "print(','.join(m for m in ('numba', 'meshcat', 'matplotlib', 'scipy', 'pinocchio', "
        "'sympy', 'dask') if m in sys.modules) or 'none')"
    )
    heavy = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True)
    print(f"import pelican_pin: {wall * 1e3:.0f} ms (best of 5); heavy modules imported: "
          f"{heavy.stdout.strip()}")  # fmt: skip


def targets(found: dict, one: dict, verify_first: float) -> None:
    """The issue's table, with this run's figures."""
    n = 1_000_000
    ns = found[("torque", n)]
    rnea, parallel = found[("refs", "torque", n)]
    floor = found[("floor", "torque", n)]
    flat = [found[("torque", m)] for m in FLAT]
    rows = [
        ("per state at N = 1e6 vs a Python loop of pin.rnea", rnea / ns, ">= 40x", rnea / ns >= 40),
        ("vs single-thread pin.rneaInParallel", parallel / ns, ">= 15x", parallel / ns >= 15),
        ("vs the streaming floor (np.add chain), same N", ns / floor, "<= 3x", ns / floor <= 3),
        ("per-state cost, max/min over N = 1e3, 1e5, 1e7", max(flat) / min(flat), "<= 1.3x",
         max(flat) / min(flat) <= 1.3),
        ("one state, one call, vs one pin.rnea call", one["torque"] / one["rnea"], "<= 3x",
         one["torque"] / one["rnea"] <= 3),
        ("first pelican-pin verify, empty cache (s)", verify_first, "< 3 s", verify_first < 3),
    ]  # fmt: skip
    print("\ntargets (torque, default backend):")
    for what, value, target, ok in rows:
        print(f"  {what:50s} {value:8.2f}  target {target:8s} {'met' if ok else 'MISSED'}")


def main() -> int:
    rng = np.random.default_rng(2026)
    print(f"bench_batch: {machine()}")
    A.precompile()  # the default path compiles each quantity once (from the disk cache here)
    ref = Pinocchio(rng)
    print("\ndefault path (backend='auto', compiled):")
    found = table(rng, ref)
    for n in (100_000,):  # the flatness row the table does not have
        s = states(n, rng)
        out = np.empty((n, 2))
        found[("torque", n)] = (
            best(lambda s=s, o=out: A.torque(s["q"], s["dq"], s["ddq"], out=o)) / n * 1e9
        )
    flat = [found[("torque", n)] for n in FLAT]
    print(f"torque ns/state at N = 1e3, 1e5, 1e7: max/min = {max(flat) / min(flat):.2f}")
    print("\nno-compile path (backend='numpy', the same formulas on numpy arrays):")
    numpy = table(rng, ref, "numpy", ops=("torque", "inertia"), sizes=(1_000, 1_000_000))
    print("compiled vs numpy path, torque at N = 1e6: "
          f"{numpy[('torque', 1_000_000)] / found[('torque', 1_000_000)]:.1f}x")  # fmt: skip
    baseline(rng, found)
    print()
    one = single_state(rng, ref)
    print()
    workers(rng)
    peak_memory(rng)
    compile_costs()
    first, _ = verify_times()
    imports()
    print(f"Pinocchio references, best over the run, ns per state: {ref.summary()}")
    targets(found, one, first)
    return 0


if __name__ == "__main__":
    sys.exit(main())
