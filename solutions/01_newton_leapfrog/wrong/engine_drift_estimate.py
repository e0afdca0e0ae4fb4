"""WRONG ANSWER (drift moves the grain with the whole-step estimate v_est instead of v_(k-1/2))."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class Leapfrog(Leapfrog):
    @ti.func
    def drift(self, e: ti.template(), i, dt):
        e.v_est[i] = e.v[i] + 0.5 * dt * e.a[i]
        e.om_est[i] = e.om[i] + 0.5 * dt * e.al[i]
        e.dx[i] = e.v_est[i] * dt     # the bug: the whole-step estimate, not the half-step velocity
        e.dth[i] = e.om_est[i] * dt
        e.x[i] += e.dx[i]
