"""Lesson 5's experiments: a disk rolling with the student's RollingSpring (see __init__.py)."""
from . import disk_track


def rolling_disk(ex, r, kn, gravity, x0, v0, omega0, mu_roll, dt, steps, every):
    """A disk of radius r on a floor (mu = 0.5, kt = 2/7 kn), rolling resistance by ex.RollingSpring:
    disk_track rows (t, x, y, vx, vy, omega) every `every` steps."""
    from demlab import Contact, ContactLaw, Run, Scene, Wall
    scene = Scene(x=[x0], r=[r], v=[v0], omega=[omega0],
                  contact=Contact(kn=kn, restitution=0.5, kt=2.0 / 7.0 * kn, mu=0.5, mu_roll=mu_roll),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))], run=Run(gravity=gravity, dt=dt))
    base = ContactLaw.from_names("hooke", "linear_history")
    law = ContactLaw(normal=base.normal, tangential=base.tangential, rolling=ex.RollingSpring())
    return disk_track(scene, law, steps, every)
