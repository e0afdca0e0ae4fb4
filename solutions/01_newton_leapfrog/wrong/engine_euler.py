"""WRONG ANSWER (explicit Euler in the engine instead of leapfrog)."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class Leapfrog(Leapfrog):
    @ti.func
    def drift(self, e: ti.template(), i, dt):
        # the bug: moves with v_k, then v_(k+1) = v_k + a_k dt (explicit Euler)
        e.dx[i] = e.v[i] * dt
        e.dth[i] = e.om[i] * dt
        e.x[i] += e.dx[i]
        e.v[i] += e.a[i] * dt
        e.om[i] += e.al[i] * dt
        e.v_est[i] = e.v[i]
        e.om_est[i] = e.om[i]

    @ti.func
    def kick(self, e: ti.template(), i, acc, alpha, dt):
        e.a[i] = acc
        e.al[i] = alpha
