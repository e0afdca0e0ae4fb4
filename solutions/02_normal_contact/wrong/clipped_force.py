"""WRONG ANSWER (the normal force clipped at zero: the linear law's pull at the end of a damped
contact is dropped, so the grain leaves earlier and faster than the lecture's e predicts)."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class SpringDashpot(SpringDashpot):
    @ti.func
    def force(self, delta_n, ddelta_n_dt, kn, gamma_n):
        return ti.max(-kn * delta_n - gamma_n * ddelta_n_dt, 0.0)
