"""Time the bound computations of pelican_pin.properties (best of a few runs, one process).

    python benchmarks/bench_properties.py [--repeat N]

Prints wall times of ``tight_bounds()`` (closed form), ``search_bounds()`` (dense search plus
scipy refinement, its import excluded), ``check_bounds(100_000)`` for the book and the tight
constants, and ``verify_section`` of :mod:`pelican_pin.verify.properties` (the part
``pelican-pin verify`` runs), with the throughput of the inequality check in pairs per second.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import pelican_pin
from pelican_pin import properties
from pelican_pin.verify.properties import verify_section


def best_of(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per case (best is kept)")
    args = parser.parse_args()
    repeat = max(1, args.repeat)

    import scipy.optimize  # noqa: F401  (import cost excluded from search_bounds)

    model = pelican_pin.load_model()
    verify_section(model, 1000, 0)  # warm up imports and caches
    pairs = 100_000
    cases = [
        ("tight_bounds()", lambda: properties.tight_bounds(), None),
        ("search_bounds()", lambda: properties.search_bounds(), None),
        ("check_bounds(100_000), book", lambda: properties.check_bounds(samples=pairs), pairs),
        (
            "check_bounds(100_000), tight",
            lambda: properties.check_bounds(samples=pairs, constants="tight"),
            pairs,
        ),
        ("verify_section(1000 states)", lambda: verify_section(model, 1000, 0), None),
    ]
    print(f"best of {repeat} runs")
    print(f"{'case':32s} {'time':>12s} {'pairs/s':>12s}")
    for name, fn, n in cases:
        t = best_of(fn, repeat)
        rate = f"{n / t:12.3g}" if n else f"{'':12s}"
        print(f"{name:32s} {t * 1e3:9.3f} ms {rate}")
    t_tight = best_of(lambda: properties.tight_bounds(), repeat)
    t_search = best_of(lambda: properties.search_bounds(), max(1, repeat // 2))
    print(f"\nsearch_bounds / tight_bounds time ratio: {t_search / t_tight:.0f}x")


if __name__ == "__main__":
    main()
