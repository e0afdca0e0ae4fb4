"""Normal contact: the lecture's regularised contact, a linear spring and a viscous dashpot.

    delta_n = |x_i - x_j| - r_i - r_j            (< 0 while the grains overlap)
    F_n     = -k_n delta_n - gamma_n d(delta_n)/dt   (positive: repulsive)

The damping coefficient gamma_n (force per velocity) comes from a damping model (damping.py).
"""
import taichi as ti


@ti.data_oriented
class LinearSpringDashpot:
    """Linear normal spring k_n with a dashpot gamma_n ("hooke" in LAMMPS terms).

    The force is not clamped at zero: during the end of unloading the dashpot may pull, as in the
    lecture's formula, so that restitution follows e = exp(-pi zeta / sqrt(1 - zeta^2)).
    """

    name = "hooke"

    @ti.func
    def force(self, delta_n, ddelta_n_dt, kn, gamma_n):
        """delta_n, ddelta_n_dt: overlap (length, < 0 in contact) and its rate (length/time).
        Returns F_n (force, positive pushes the grains apart)."""
        return -kn * delta_n - gamma_n * ddelta_n_dt
