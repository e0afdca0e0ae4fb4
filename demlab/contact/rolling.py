"""Rolling resistance: a spring on the relative rotation, bounded by mu_roll r_eff F_n.

    theta_r += (dtheta_i - dtheta_j)        (relative rolling angle, radians)
    M_r      = -k_r theta_r ,  |M_r| <= mu_roll r_eff F_n     (held at the bound while rolling)
The moment M_r acts on grain i and -M_r on grain j. k_r defaults to k_t r_eff^2 (k_n r_eff^2 for
frictionless grains), a common elastic-plastic rolling model (Ai et al. 2011, type C idea).
"""
import taichi as ti


@ti.data_oriented
class RollingSpring:
    """Elastic-plastic rolling resistance ("sds" in LAMMPS terms, without its dashpot)."""

    name = "sds"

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
