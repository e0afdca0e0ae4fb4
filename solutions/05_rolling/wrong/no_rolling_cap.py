"""WRONG ANSWER (no cap on the rolling moment: an elastic spring that never lets the disk roll)."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class RollingSpring(RollingSpring):
    @ti.func
    def update(self, theta_r, dtheta, f_n, k_r, mu_roll, r_eff):
        th = theta_r + dtheta
        return -k_r * th, th
