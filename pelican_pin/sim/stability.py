"""Whether a fixed step keeps the closed loop's decaying modes decaying: the check before a run.

:func:`step_warning` linearises the closed loop (the arm, the controller and its state) at
``t = 0`` by central differences, ``ẋ = J x``, and asks whether one step of the method makes a
mode grow that the loop itself does not: the run would then be wrong without diverging to NaN
(a PD with gravity compensation at ``dt = 12 ms`` ended 0.04 rad off its set point,
"converged"). RK4 multiplies each mode ``λ`` of ``J`` by ``R(λ dt)``, ``R(z) = 1 + z + z²/2 +
z³/6 + z⁴/24``: a mode that decays (``Re λ dt < -10⁻³``) but that ``|R| > 1`` makes grow is
said. The simulator's Euler is semi-implicit (``q̇`` first, then ``q`` with the new ``q̇``),
whose step is the matrix ``S = I + dt J + dt² E J`` (``E`` moves the ``q̈`` rows onto the
``q`` rows), not a function of ``λ`` alone: a step is too long when ``S`` has more modes growing
by over ``10⁻⁶`` a step than ``J`` has modes that do not decay.
It is a statement about the start only: a loop that stiffens later can still diverge (the run's
own check), and undamped modes (a free swing) are left to the method's known drift.
"""

from __future__ import annotations

import math

import numpy as np

from .rhs import RightHandSide

__all__ = ["amplification", "euler_growth", "step_warning"]

#: At most this many states are linearised (a strided sample of a larger batch).
MAX_STATES = 256


def amplification(z: np.ndarray) -> np.ndarray:
    """``|R(z)|``, the factor by which one RK4 step scales the mode ``ẋ = λ x``, ``z = λ dt``."""
    return np.abs(1.0 + z * (1.0 + z * (1.0 / 2.0 + z * (1.0 / 6.0 + z / 24.0))))


def euler_growth(jac: np.ndarray, dt: float) -> np.ndarray:
    """Per state, the largest factor by which one semi-implicit Euler step scales a mode of
    ``ẋ = J x`` (``jac``: (n, k, k), ``x = [q, q̇, z]``): the spectral radius of ``S = I +
    dt J + dt² E J``, ``E`` moving the ``q̈`` rows onto the ``q`` rows (``q ← q + dt q̇_new``)."""
    return np.abs(np.linalg.eigvals(_euler_step(jac, dt))).max(axis=1)


def _euler_step(jac: np.ndarray, dt: float) -> np.ndarray:
    step = np.eye(jac.shape[2]) + dt * jac  # (n, k, k)
    step[..., :2, :] += dt * dt * jac[..., 2:4, :]
    return step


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
        lam = np.linalg.eigvals(jac)
    if method == "euler":
        return _euler_warning(jac, lam, dt)
    lam = lam.ravel()
    # Decaying by at least 0.1 % a step: slower is below what a step resolves.
    decaying = lam[lam.real * dt < -1e-3]
    grows = decaying[amplification(decaying * dt) > 1.0 + 1e-9]
    if grows.size == 0:
        return None
    worst = complex(grows[np.argmax(amplification(grows * dt))])
    mode = f"{worst.real:.4g}" if abs(worst.imag) <= 1e-9 * abs(worst) else f"{worst:.4g}"
    # The longest stable step, by bisection (each mode's stable steps along its ray from the
    # origin form one interval).
    lo, hi = 0.0, dt
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if (amplification(decaying * mid) <= 1.0 + 1e-9).all():
            lo = mid
        else:
            hi = mid
    return (
        f"dt = {dt:g} s is too long for method 'rk4': the closed loop linearised at t = 0 "
        f"has a mode λ = {mode} 1/s that decays, which each step multiplies by "
        f"{float(amplification(np.array(worst * dt))):.5g}; the run will not follow the arm. "
        f"Steps below {lo:.4g} s keep every such mode decaying (use about half that)"
    )


def _euler_warning(jac: np.ndarray, lam: np.ndarray, dt: float) -> str | None:
    """:func:`step_warning` for semi-implicit Euler, whose modes are not those of ``J`` one by
    one: a step too long when some state's step has more growing modes (``|μ| > 1 + 10⁻⁶``)
    than its loop has modes that do not decay (``Re λ dt >= -10⁻³``, as for RK4)."""

    def excess(h: float) -> np.ndarray:
        with np.errstate(all="ignore"):
            step = np.abs(np.linalg.eigvals(_euler_step(jac, h)))
        return (step > 1.0 + 1e-6).sum(axis=1) - (lam.real * h >= -1e-3).sum(axis=1)  # (n,)

    worst = excess(dt)
    if worst.max() <= 0:
        return None
    lo, hi = 0.0, dt
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if (excess(mid) <= 0).all():
            lo = mid
        else:
            hi = mid
    i = int(np.argmax(worst))
    n, factor = int(worst[i]), float(euler_growth(jac, dt)[i])
    return (
        f"dt = {dt:g} s is too long for method 'euler': one semi-implicit Euler step makes "
        f"{n} decaying mode{'s' if n > 1 else ''} of the closed loop linearised at t = 0 grow, "
        f"by up to {factor:.5g} a step; the run will not follow the arm. Steps below "
        f"{lo:.4g} s keep every such mode decaying (use about half that)"
    )
