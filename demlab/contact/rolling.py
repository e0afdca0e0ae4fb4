"""Rolling resistance: a spring on the relative rotation, bounded by mu_roll r_eff F_n.

    theta_r += (dtheta_i - dtheta_j)        (relative rolling angle, radians)
    M_r      = -k_r theta_r ,  |M_r| <= mu_roll r_eff F_n     (held at the bound while rolling)
The moment M_r acts on grain i and -M_r on grain j. k_r defaults to k_t r_eff^2 (k_n r_eff^2 for
frictionless grains), a common elastic-plastic rolling model (Ai et al. 2011, type C idea): that
default is `RollingSpring.k_roll` (host) and `k_r` (kernels), nowhere else.
"""
import taichi as ti

from ..errors import SceneError
from .model import Param, SubModel, non_negative, positive

# in the parameter field, k_roll = K_ROLL_DEFAULT means "k_t r*^2" (evaluated per contact)
K_ROLL_DEFAULT = -1.0


@ti.data_oriented
class RollingSpring(SubModel):
    """Elastic-plastic rolling resistance ("sds" in LAMMPS terms, without its dashpot).

    `formula`: an object whose `update(theta_r, dtheta, f_n, k_r, mu_roll, r_eff)` replaces this
    one's (a student's exercise)."""

    kind = "rolling"
    name = "sds"
    params = (Param("mu_roll", lambda c: c.mu_roll),
              Param("k_roll", lambda c: c.k_roll if c.k_roll is not None else K_ROLL_DEFAULT))
    history = ("theta_r",)
    odd_history = ("theta_r",)      # theta_i - theta_j

    def __init__(self, formula=None):
        super().__init__()
        self.formula = self if formula is None else formula
        self.default_slot = None    # the stiffness k_r defaults from, times r*^2 (ContactLaw.bind)
        self.has_default = False    # a scene without one must give k_roll (ContactLaw.complete)

    @ti.func
    def update(self, theta_r, dtheta, f_n, k_r, mu_roll, r_eff):
        """Returns (M_r on grain i, new theta_r)."""
        th = theta_r + dtheta
        m = -k_r * th
        cap = mu_roll * r_eff * ti.max(f_n, 0.0)
        if ti.abs(m) > cap:
            m = cap if m > 0 else -cap
            th = -m / k_r
        return m, th

    @ti.func
    def k_r(self, prm: ti.template(), r_eff):
        k = prm[ti.static(self.slot["k_roll"])]
        if ti.static(self.has_default):
            if k == K_ROLL_DEFAULT:
                k = prm[ti.static(self.default_slot)] * r_eff * r_eff
        return k

    @ti.func
    def evaluate(self, prm: ti.template(), g, h, f_n):
        """(M_r, h with the new theta_r, energy dissipated over the step) at a contact of geometry g."""
        k = ti.static(self.hslot["theta_r"])
        k_r = self.k_r(prm, g.r_eff)
        theta_r = h[k]
        m_r, theta_new = self.formula.update(theta_r, g.dtheta, f_n, k_r, prm[ti.static(self.slot["mu_roll"])], g.r_eff)
        diss = -(m_r + 0.5 * k_r * (theta_new - theta_r)) * g.dtheta - 0.5 * k_r * (theta_new * theta_new - theta_r * theta_r)
        h_new = h
        h_new[k] = theta_new
        return m_r, h_new, diss

    @ti.func
    def released(self, prm: ti.template(), h, r_eff):
        theta_r = h[ti.static(self.hslot["theta_r"])]
        return 0.5 * self.k_r(prm, r_eff) * theta_r * theta_r

    # ---------------------------------------------------------------- host side
    @staticmethod
    def k_roll(contact, r_eff):
        """k_r (moment per radian) of contacts of radius r_eff: given, or k_t r*^2 (k_n r*^2 when
        frictionless)."""
        if contact.k_roll is not None:
            return contact.k_roll + 0.0 * r_eff
        return (contact.kt if contact.kt is not None else contact.kn) * r_eff ** 2

    def validate(self, contact):
        non_negative(contact.mu_roll, "contact.mu_roll", "e.g. mu_roll = 0.1, or omit it")
        if contact.k_roll is not None:
            positive(contact.k_roll, "contact.k_roll", "e.g. omit it (default kt r*^2)")

    def stiffness(self, contact, r_eff, overlap, wall=False):
        return self.k_roll(contact, r_eff)

    def lammps(self, contact, k_r, r_eff):
        """LAMMPS' rolling spring is a force on the rolling displacement R* theta with moment arm
        R*: its k_roll = k_r / R*^2. No rolling dashpot."""
        return ["rolling", "sds", k_r / r_eff ** 2, 0.0, contact.mu_roll]

    def energy(self, contact, history, delta_n, r_eff):
        return 0.5 * self.k_roll(contact, r_eff) * history["theta_r"] ** 2
