"""WRONG ANSWER (sign error in the dashpot: it pushes along the relative velocity)."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class SpringDashpot(SpringDashpot):
    @ti.func
    def force(self, delta_n, ddelta_n_dt, kn, gamma_n):
        return -kn * delta_n + gamma_n * ddelta_n_dt
