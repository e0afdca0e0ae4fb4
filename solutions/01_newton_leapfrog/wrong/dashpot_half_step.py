"""WRONG ANSWER (the dashpots read the half-step velocity v_(k-1/2) instead of the estimate of v_k)."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class Leapfrog(Leapfrog):
    @ti.func
    def drift(self, e: ti.template(), i, dt):
        e.v_est[i] = e.v[i]      # the bug: v_(k-1/2), not v_(k-1/2) + a_(k-1) dt/2
        e.om_est[i] = e.om[i]
        e.dx[i] = e.v[i] * dt
        e.dth[i] = e.om[i] * dt
        e.x[i] += e.dx[i]
