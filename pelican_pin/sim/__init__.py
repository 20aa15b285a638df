"""Closed-loop simulation of the Pelican: ``M(q) q̈ + C(q, q̇) q̇ + g(q) = sat(u(t, q, q̇))``.

:func:`simulate` integrates the state-space form of Sect. 5.3, ``d/dt [q; q̇] =
[q̇; M⁻¹(τ - C q̇ - g)]``, for a batch of initial states at once, under a controller from
:mod:`pelican_pin.control` (or any callable ``u(t, q, dq) -> τ``). Torques are clipped at the
URDF's effort limits (150 N m shoulder, 15 N m elbow) unless ``saturate=False``; the result
says when and where the limits bite. Joint position and velocity limits are *not* enforced
(neither Pinocchio's ``aba`` nor the book's model has them).

Faces (``face=``): ``"analytic"`` (the closed form, batched numpy; the default) and
``"pinocchio"`` (``pinocchio.aba`` on the URDF, per state), or any face object. Methods:
``"rk4"`` (classic fixed step), ``"euler"`` (semi-implicit: ``q̇`` first, then ``q`` with the
new ``q̇``) and ``"dop853"`` (scipy's adaptive 8th order, for reference runs; ``dt`` is then the
output grid). Every method integrates the one right-hand side of :mod:`pelican_pin.sim.rhs`.

Control: by default the controller is a *continuous-time* law: it is evaluated at every
stage of every step (four times per RK4 step, at every right-hand side DOP853 asks for), as in
the book's analysis. ``control_period=T`` makes it *digital* (sample and hold, the way such arms
run): it is evaluated at ``t = 0, T, 2T, ...`` on the state sampled there, and the torque and the
derivative of the controller's state are held constant until the next sample (a zero-order
hold; a controller state such as PID's integral is then updated by forward Euler over each
period). ``T`` must be a whole number of steps ``dt``.

Speed: RK4 runs of at least :data:`FUSE_AT` state-steps on the analytic face, each step
counting its batch plus :data:`STEP_COST` states for its fixed cost (one state fuses from
9,991 steps, a batch of 1000 from 5,000), take the compiled passes of
:mod:`pelican_pin.sim.fused` (compiled once per kind of controller, cached on disk: 15-40 s
the first time on 2 cores; a second or so afterwards),
with the numbers of the numpy step on numpy's arithmetic; smaller runs stay on numpy, and so
does every run with ``PELICAN_PIN_NO_COMPILE=1`` (as the analytic face's ``backend="auto"``).

Reproducibility: the numpy step calls the analytic face with ``backend="auto"``, which takes
its compiled loops once the calls of a process have cost their compile work (about a thousand
calls of a quantity, :mod:`pelican_pin.analytic`); those loops give the numpy path's bits, so
a run gives the same numbers before and after they take over, and as the compiled passes (the
PD family; a few ulps for laws whose sums the numpy controller orders otherwise).

Divergence: a state that becomes NaN or inf stops the run with a :class:`PelicanError` saying
when, and suggesting a smaller ``dt``. A controller whose torques go wrong at some instant (the
wrong shape, or NaN at a finite state) stops it with an error naming the controller and the time.

Energy: :func:`energy` gives ``E = K + U`` along a run; :func:`power_residual` the balance
``E(t) - E(0) - ∫₀ᵗ q̇ᵀ τ ds`` (zero for the exact solution, since ``dE/dt = q̇ᵀ τ``).

Modules: :mod:`~pelican_pin.sim.closed_loop` (:func:`simulate`), :mod:`~pelican_pin.sim.rhs`
(the right-hand side), :mod:`~pelican_pin.sim.integrators`, :mod:`~pelican_pin.sim.fused`,
:mod:`~pelican_pin.sim.result` (:class:`SimResult`, its ``.npz`` file, energy). The command
``pelican-pin simulate`` is :mod:`pelican_pin.cli.sim`; the independent cross-check of this
simulator in MuJoCo is :mod:`pelican_pin.mujoco_sim`.
"""

from __future__ import annotations

from .closed_loop import simulate
from .result import Saturation, SimResult, energy, power, power_residual

__all__ = [
    "Saturation",
    "SimResult",
    "energy",
    "power",
    "power_residual",
    "simulate",
]

#: RK4 runs of at least this much numpy work on the analytic face take the compiled passes
#: (:mod:`pelican_pin.sim.fused`): work counted in state-steps, each step adding
#: :data:`STEP_COST` states for its fixed cost. 1e7 is 3-9 s of numpy steps at the first
#: fused run of each batch size (two machines), against 0.7-3.4 s on the passes plus 1-3 s to
#: load them from the disk cache; their first compile takes 15-40 s (one loop a law for
#: RK4's four stages; 37-90 s with one loop a stage) (``benchmarks/bench_fuse.py`` measures
#: each). Read at every run, so it can be changed.
FUSE_AT = 10_000_000

#: What the fixed cost of one numpy RK4 step (its calls, checks and small arrays) is worth in
#: states of its arithmetic: 440-850 µs against 0.4-0.85 µs a state, 1000-1100 states
#: (``benchmarks/bench_fuse.py``). Without it, one state over 999 s (999,000 state-steps)
#: stayed on numpy, 4.3-5.8 times slower.
STEP_COST = 1000
