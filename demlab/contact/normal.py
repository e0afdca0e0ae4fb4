"""Normal contact: the lecture's regularised contact, a linear spring and a viscous dashpot.

    delta_n = |x_i - x_j| - r_i - r_j            (< 0 while the grains overlap)
    F_n     = -k_n delta_n - gamma_n d(delta_n)/dt   (positive: repulsive)

The damping coefficient gamma_n (force per velocity) comes from the law's dashpot (damping.py),
evaluated with the model's tangent stiffness.
"""
import taichi as ti

from .damping import zeta_from_restitution
from .model import Param, SubModel, positive


@ti.data_oriented
class LinearSpringDashpot(SubModel):
    """Linear normal spring k_n with a dashpot gamma_n ("hooke" in LAMMPS terms).

    The force is not clamped at zero: during the end of unloading the dashpot may pull, as in the
    lecture's formula, so that restitution follows e = exp(-pi zeta / sqrt(1 - zeta^2)).
    `formula`: an object whose `force(delta_n, ddelta_n_dt, kn, gamma_n)` replaces this one's (a
    student's exercise); everything else (parameters, energy, time step) stays the linear law's.
    """

    kind = "normal"
    name = "hooke"
    params = (Param("kn", lambda c: c.kn),)

    def __init__(self, formula=None):
        super().__init__()
        self.formula = self if formula is None else formula

    @ti.func
    def force(self, delta_n, ddelta_n_dt, kn, gamma_n):
        """delta_n, ddelta_n_dt: overlap (length, < 0 in contact) and its rate (length/time).
        Returns F_n (force, positive pushes the grains apart)."""
        return -kn * delta_n - gamma_n * ddelta_n_dt

    @ti.func
    def evaluate(self, prm: ti.template(), g, dashpot: ti.template()):
        """(F_n, energy the dashpot dissipates over the step) at a contact of geometry g."""
        kn = prm[ti.static(self.slot["kn"])]
        gamma_n = dashpot.gamma(prm, g.m_eff, kn)
        return self.formula.force(g.delta_n, g.vn, kn, gamma_n), gamma_n * g.vn * g.vn * g.dt

    # ---------------------------------------------------------------- host side
    def validate(self, contact):
        positive(contact.kn, "contact.kn", "e.g. kn = 1.0e5")

    def stiffness(self, contact, r_eff, overlap, wall=False):
        """k_n (force/length): constant."""
        return contact.kn + 0.0 * r_eff

    def energy(self, contact, delta_n, r_eff, wall=False):
        """0.5 k_n delta_n^2 per contact (numpy arrays)."""
        return 0.5 * contact.kn * delta_n ** 2

    def zeta_from_restitution(self, e):
        return zeta_from_restitution(e)

    def lammps(self, contact, eta_n):
        """pair_style granular's normal words (eta_n: LAMMPS' damping coefficient, `damping velocity`)."""
        return ["hooke", contact.kn, eta_n]
