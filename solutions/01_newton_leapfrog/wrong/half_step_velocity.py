"""WRONG ANSWER (reports the half-step velocity v_(k+1/2) as the whole-step one)."""
from demlab.grading import based_on

based_on(__file__, globals())


def leapfrog(x0, v0, accel, dt, n_steps):
    x0 = np.asarray(x0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    x = np.empty((n_steps + 1,) + x0.shape)
    v = np.empty((n_steps + 1,) + x0.shape)
    x[0], v[0] = x0, v0
    v_half = v0 + 0.5 * dt * np.asarray(accel(x0), dtype=float)
    for k in range(n_steps):
        x[k + 1] = x[k] + dt * v_half
        a = np.asarray(accel(x[k + 1]), dtype=float)
        v_half = v_half + dt * a
        v[k + 1] = v_half   # the bug: reports the half-step velocity as v_k
    return dt * np.arange(n_steps + 1), x, v
