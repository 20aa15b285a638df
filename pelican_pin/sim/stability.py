"""Whether a fixed step keeps the closed loop's decaying modes decaying: the check before a run.

A fixed-step method multiplies a linear mode ``ẋ = λ x`` by ``R(λ dt)`` per step (RK4:
``R(z) = 1 + z + z²/2 + z³/6 + z⁴/24``; explicit Euler: ``1 + z``). :func:`step_warning`
linearises the closed loop (the arm, the controller and its state) at ``t = 0`` by central
differences and looks for a mode that decays (``Re λ dt < -10⁻³``) but that the step makes grow
(``|R(λ dt)| > 1``): the run would then be wrong without diverging to NaN (a PD with gravity
compensation at ``dt = 12 ms`` ended 0.04 rad off its set point, "converged"). It is a
statement about the start only: a loop that stiffens later can still diverge (the run's own
check), and undamped modes (a free swing) are left to the method's known drift.
"""

from __future__ import annotations

import math

import numpy as np

from .rhs import RightHandSide

__all__ = ["amplification", "step_warning"]

#: At most this many states are linearised (a strided sample of a larger batch).
MAX_STATES = 256


def amplification(method: str, z: np.ndarray) -> np.ndarray:
    """``|R(z)|``, the factor by which one step of ``method`` ("rk4" or "euler") scales the
    mode ``ẋ = λ x`` with ``z = λ dt``."""
    if method == "euler":
        return np.abs(1.0 + z)
    return np.abs(1.0 + z * (1.0 + z * (1.0 / 2.0 + z * (1.0 / 6.0 + z / 24.0))))


def _jacobians(
    rhs: RightHandSide, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None
) -> np.ndarray:
    """``∂f/∂x`` (n, k, k) of ``f = (q̇, q̈, ż)`` at ``t = 0`` for the n states (central
    differences, a step of ``1e-6`` relative to each coordinate, at least ``1e-6``)."""
    nz = 0 if z is None else z.shape[-1]
    x = np.concatenate([q, dq] if z is None else [q, dq, z], axis=-1)
    k = x.shape[-1]

    def f(x: np.ndarray) -> np.ndarray:
        zs = None if nz == 0 else x[..., 4:]
        s = rhs(0.0, x[..., :2], x[..., 2:4], zs)
        ddq = np.broadcast_to(s.ddq, x[..., :2].shape)
        if zs is None or s.dz is None:
            return np.concatenate([x[..., 2:4], ddq], axis=-1)
        return np.concatenate([x[..., 2:4], ddq, np.broadcast_to(s.dz, zs.shape)], axis=-1)

    jac = np.empty((*x.shape[:-1], k, k))
    for i in range(k):
        h = 1e-6 * np.maximum(1.0, np.abs(x[..., i]))
        up, down = x.copy(), x.copy()
        up[..., i] += h
        down[..., i] -= h
        jac[..., :, i] = (f(up) - f(down)) / (2.0 * h[..., None])
    return jac.reshape(-1, k, k)


def step_warning(
    rhs: RightHandSide,
    q0: np.ndarray,
    dq0: np.ndarray,
    z0: np.ndarray | None,
    dt: float,
    method: str,
) -> str | None:
    """None when ``dt`` keeps every decaying mode of the closed loop at ``t = 0`` decaying
    under ``method``; else what is wrong and the longest step that would keep them."""
    with np.errstate(all="ignore"):
        jac = _jacobians(rhs, q0, dq0, z0)
        if not np.isfinite(jac).all():
            return None  # (a kink or a blow-up at the start: the run's own checks speak)
        jac = jac[:: max(1, math.ceil(len(jac) / MAX_STATES))]
        lam = np.linalg.eigvals(jac).ravel()
    # Decaying by at least 0.1 % a step: slower is below what a step resolves (a free swing
    # away from rest linearises to modes of real part -1e-4 1/s, which Euler keeps at |R| = 1).
    decaying = lam[lam.real * dt < -1e-3]
    grows = decaying[amplification(method, decaying * dt) > 1.0 + 1e-9]
    if grows.size == 0:
        return None
    worst = complex(grows[np.argmax(amplification(method, grows * dt))])
    mode = f"{worst.real:.4g}" if abs(worst.imag) <= 1e-9 * abs(worst) else f"{worst:.4g}"
    # The longest stable step, by bisection (each mode's stable steps along its ray from the
    # origin form one interval, for both methods).
    lo, hi = 0.0, dt
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if (amplification(method, decaying * mid) <= 1.0 + 1e-9).all():
            lo = mid
        else:
            hi = mid
    return (
        f"dt = {dt:g} s is too long for method {method!r}: the closed loop linearised at t = 0 "
        f"has a mode λ = {mode} 1/s that decays, which each step multiplies by "
        f"{amplification(method, np.array(worst * dt)):.3g}; the run will not follow the arm. "
        f"Steps below {lo:.4g} s keep every such mode decaying (use about half that)"
    )
