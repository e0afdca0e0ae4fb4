"""Lesson 4's experiments: the student's CoulombSpring inside Taichi kernels (see __init__.py)."""
import numpy as np

from . import disk_track


def coulomb_update(ex, rows):
    """ex.CoulombSpring().update on each row (delta_t, du_t, v_t, f_n, kt, gamma_t, mu), inside a
    Taichi kernel: an array of rows (F_t, new delta_t)."""
    import taichi as ti
    from demlab import runtime
    runtime.init()
    model = ex.CoulombSpring()
    rows = np.asarray(rows, dtype=np.float64).reshape(-1, 7)
    n = len(rows)
    inp = ti.field(ti.f64, shape=(n, 7))
    out = ti.field(ti.f64, shape=(n, 2))
    inp.from_numpy(rows)

    @ti.kernel
    def run():
        for q in range(n):
            ft, d = model.update(inp[q, 0], inp[q, 1], inp[q, 2], inp[q, 3], inp[q, 4], inp[q, 5], inp[q, 6])
            out[q, 0] = ft
            out[q, 1] = d

    run()
    return out.to_numpy()


def disk_on_floor(ex, r, kn, gravity, x0, v0, omega0, mu, restitution, dt, steps, every):
    """A disk of radius r on a floor (kt = 2/7 kn), friction by ex.CoulombSpring: disk_track rows
    (t, x, y, vx, vy, omega) every `every` steps."""
    from demlab import Contact, ContactLaw, Run, Scene, Wall
    scene = Scene(x=[x0], r=[r], v=[v0], omega=[omega0],
                  contact=Contact(kn=kn, restitution=restitution, kt=2.0 / 7.0 * kn, mu=mu),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))], run=Run(gravity=gravity, dt=dt))
    law = ContactLaw(normal=ContactLaw.from_names().normal, tangential=ex.CoulombSpring())
    return disk_track(scene, law, steps, every)
