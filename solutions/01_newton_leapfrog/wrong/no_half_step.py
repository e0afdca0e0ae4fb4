"""WRONG ANSWER (no half-step start: v_1/2 = v_0)."""
from demlab.grading import based_on

based_on(__file__, globals())


def leapfrog(x0, v0, accel, dt, n_steps):
    x0 = np.asarray(x0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    x = np.empty((n_steps + 1,) + x0.shape)
    v = np.empty((n_steps + 1,) + x0.shape)
    x[0], v[0] = x0, v0
    v_half = v0 + 0.0 * np.asarray(accel(x0), dtype=float)   # the bug: starts from v0 (symplectic Euler)
    for k in range(n_steps):
        x[k + 1] = x[k] + dt * v_half
        a = np.asarray(accel(x[k + 1]), dtype=float)
        v[k + 1] = v_half + 0.5 * dt * a
        v_half = v_half + dt * a
    return dt * np.arange(n_steps + 1), x, v
