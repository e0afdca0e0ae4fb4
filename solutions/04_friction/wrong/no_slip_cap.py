"""WRONG ANSWER (no slip cap: the tangential spring is never limited by mu F_n)."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class CoulombSpring(CoulombSpring):
    @ti.func
    def update(self, delta_t, du_t, v_t, f_n, kt, gamma_t, mu):
        d_new = delta_t + du_t
        return -kt * d_new - gamma_t * v_t, d_new
