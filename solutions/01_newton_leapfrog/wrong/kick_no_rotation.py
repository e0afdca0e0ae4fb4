"""WRONG ANSWER (the kick never updates the angular velocity: grains never spin up)."""
from demlab.grading import based_on

based_on(__file__, globals())


@exercise
@ti.data_oriented
class Leapfrog(Leapfrog):
    @ti.func
    def kick(self, e: ti.template(), i, acc, alpha, dt):
        e.a[i] = acc
        e.al[i] = alpha
        e.v[i] += acc * dt      # the bug: e.om[i] is left as it was
