"""Time integrators: the lecture's leapfrog (default) and three others for comparison.

Each integrator splits a step into `drift` (before the forces: new positions, and the velocity
estimate v_est used by the dashpots) and `kick` (after the forces: new velocities). The engine
stores per grain: x, v (its meaning depends on the scheme), a (last acceleration), v_est, and the
displacement dx of the step (the tangential springs integrate it). Rotation follows the same rule.

Leapfrog, as in the lecture (v holds the half-step velocity v_{k+1/2}):
    x_k     = x_{k-1} + v_{k-1/2} dt
    v_k     = v_{k-1/2} + a_{k-1} dt/2        (only for the dashpots)
    a_k     = F_k / m ;   v_{k+1/2} = v_{k-1/2} + a_k dt
started with v_{1/2} = v_0 + a_0 dt/2, so that free fall is exact at whole steps.
"""
import taichi as ti


@ti.data_oriented
class Leapfrog:
    name = "leapfrog"
    order = 2
    start_factor = 0.5      # v <- v0 + start_factor * a0 * dt before the first step
    output_shift = -0.5     # whole-step velocity = v + output_shift * a * dt

    @ti.func
    def drift(self, e: ti.template(), i, dt):
        e.v_est[i] = e.v[i] + 0.5 * dt * e.a[i]
        e.om_est[i] = e.om[i] + 0.5 * dt * e.al[i]
        e.dx[i] = e.v[i] * dt
        e.dth[i] = e.om[i] * dt
        e.x[i] += e.dx[i]

    @ti.func
    def kick(self, e: ti.template(), i, acc, alpha, dt):
        e.a[i] = acc
        e.al[i] = alpha
        e.v[i] += acc * dt
        e.om[i] += alpha * dt


@ti.data_oriented
class VelocityVerlet:
    """Velocity Verlet: v holds the whole-step velocity; same positions as leapfrog."""
    name = "velocity_verlet"
    order = 2
    start_factor = 0.0
    output_shift = 0.0

    @ti.func
    def drift(self, e: ti.template(), i, dt):
        vh = e.v[i] + 0.5 * dt * e.a[i]
        oh = e.om[i] + 0.5 * dt * e.al[i]
        e.v_est[i] = vh + 0.5 * dt * e.a[i]
        e.om_est[i] = oh + 0.5 * dt * e.al[i]
        e.v[i] = vh
        e.om[i] = oh
        e.dx[i] = vh * dt
        e.dth[i] = oh * dt
        e.x[i] += e.dx[i]

    @ti.func
    def kick(self, e: ti.template(), i, acc, alpha, dt):
        e.a[i] = acc
        e.al[i] = alpha
        e.v[i] += 0.5 * dt * acc
        e.om[i] += 0.5 * dt * alpha


@ti.data_oriented
class SymplecticEuler(Leapfrog):
    """Semi-implicit Euler: v_{k+1} = v_k + a_k dt, then x_{k+1} = x_k + v_{k+1} dt (first order).
    Leapfrog's kick, a full-step start and no half-step estimate for the dashpots."""
    name = "symplectic_euler"
    order = 1
    start_factor = 1.0
    output_shift = -1.0

    @ti.func
    def drift(self, e: ti.template(), i, dt):
        e.v_est[i] = e.v[i]
        e.om_est[i] = e.om[i]
        e.dx[i] = e.v[i] * dt
        e.dth[i] = e.om[i] * dt
        e.x[i] += e.dx[i]


@ti.data_oriented
class ExplicitEuler:
    """Forward Euler: x_{k+1} = x_k + v_k dt and v_{k+1} = v_k + a_k dt (first order, unstable
    for an undamped spring at any dt: a counter-example for the lessons)."""
    name = "explicit_euler"
    order = 1
    start_factor = 0.0
    output_shift = 0.0

    @ti.func
    def drift(self, e: ti.template(), i, dt):
        e.dx[i] = e.v[i] * dt
        e.dth[i] = e.om[i] * dt
        e.x[i] += e.dx[i]
        e.v[i] += e.a[i] * dt
        e.om[i] += e.al[i] * dt
        e.v_est[i] = e.v[i]
        e.om_est[i] = e.om[i]

    @ti.func
    def kick(self, e: ti.template(), i, acc, alpha, dt):
        e.a[i] = acc
        e.al[i] = alpha


INTEGRATORS = {c.name: c for c in (Leapfrog, VelocityVerlet, SymplecticEuler, ExplicitEuler)}


def get(name_or_obj):
    """An integrator object from its name (or the object itself, e.g. a student's)."""
    if isinstance(name_or_obj, str):
        from .errors import SceneError
        if name_or_obj not in INTEGRATORS:
            raise SceneError(f"run.integrator = {name_or_obj!r} is unknown; fix: use one of {sorted(INTEGRATORS)}")
        return INTEGRATORS[name_or_obj]()
    return name_or_obj
