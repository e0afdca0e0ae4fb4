"""WRONG ANSWER (the force is capped but the spring keeps stretching while sliding)."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class CoulombSpring(CoulombSpring):
    @ti.func
    def update(self, delta_t, du_t, v_t, f_n, kt, gamma_t, mu):
        d_new = delta_t + du_t
        ft = -kt * d_new - gamma_t * v_t
        cap = mu * ti.max(f_n, 0.0)
        if ti.abs(ft) > cap:
            ft = cap if ft > 0 else -cap   # the bug: d_new is not held at the bound
        return ft, d_new
