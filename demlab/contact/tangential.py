"""Tangential contact: an incremental spring k_t with Coulomb slip (the lecture's friction).

    delta_t += du_t                        (relative tangential displacement of the contact points)
    F_t      = -k_t delta_t - gamma_t v_t  (trial force)
    if |F_t| > mu F_n:  F_t = sign(F_t) mu F_n   and the spring is held at the bound,
                        delta_t = -(F_t + gamma_t v_t) / k_t   (= -/+ mu F_n / k_t without dashpot)
The spring is reset to zero by the engine when the contact opens.
"""
import taichi as ti


@ti.data_oriented
class CoulombSpring:
    """Incremental tangential spring with a Coulomb slider ("linear_history" in LAMMPS terms)."""

    name = "linear_history"

    @ti.func
    def update(self, delta_t, du_t, v_t, f_n, kt, gamma_t, mu):
        """delta_t: spring elongation (length) before the step; du_t: tangential displacement
        increment of this step (length); v_t: relative tangential velocity (for the dashpot);
        f_n: normal force. Returns (F_t on grain i along t, new delta_t)."""
        dt_new = delta_t + du_t
        ft = -kt * dt_new - gamma_t * v_t
        cap = mu * ti.max(f_n, 0.0)
        if ti.abs(ft) > cap:
            ft = cap if ft > 0 else -cap
            dt_new = -(ft + gamma_t * v_t) / kt
        return ft, dt_new
