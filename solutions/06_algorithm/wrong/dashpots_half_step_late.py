"""WRONG ANSWER (the dashpots are fed v_(k-1/2), the last half-step velocity, instead of v_k ~ v_(k-1/2) + a_(k-1) dt/2)."""
from demlab.grading import based_on

based_on(__file__, globals())


def run_box(x0, v0, r, m, kn, gamma_n, L, dt, steps, every=10):
    x = np.array(x0, float)
    v = np.array(v0, float)
    m = np.asarray(m, float)

    def accel(x, v):
        fc, pc = contact_forces(x, v, r, kn, gamma_n)
        fw, pw = wall_forces(x, v, r, kn, gamma_n, L)
        return (fc + fw) / m[:, None], pc + pw

    a, p = accel(x, v)
    rec = {"t": [], "kinetic": [], "elastic": [], "dissipated": []}

    def record(k, vk, diss):
        e = energies(x, vk, r, m, kn, L)
        rec["t"].append(k * dt)
        rec["kinetic"].append(e["kinetic"])
        rec["elastic"].append(e["elastic"])
        rec["dissipated"].append(diss)

    dissipated = 0.0
    record(0, v, dissipated)
    vh = v + 0.5 * dt * a
    for k in range(1, steps + 1):
        x = x + vh * dt
        vk = vh                     # the dashpots see v_(k-1/2): half a step late
        a, p = accel(x, vk)
        dissipated += p * dt
        vh_new = vh + a * dt
        vk = 0.5 * (vh + vh_new)
        vh = vh_new
        if k % every == 0 or k == steps:
            record(k, vk, dissipated)
    out = {key: np.array(val) for key, val in rec.items()}
    out["x"], out["v"] = x, vk
    return out


# --------------------------------------------------------------------------- your prediction
def predict_energy_error_ratio():
    """Your prediction, written before you run the notebook's "second order in time" cell: the
    undamped box of 12 grains is run with dt = t_c / 10 and again with dt = t_c / 30. By what factor
    is the largest energy error (kinetic + elastic, against its initial value) smaller in the
    second run? Return that factor, a number."""
    # the leapfrog (Verlet) is second order: an energy error ~ dt^2 shrinks (30 / 10)^2 times
    return 9.0
