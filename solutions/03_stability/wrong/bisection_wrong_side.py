"""WRONG ANSWER (bisection keeps the wrong half)."""
from demlab.grading import based_on

based_on(__file__, globals())


def find_threshold(is_stable, dt_lo, dt_hi, rel_tol=1e-3):
    while dt_hi - dt_lo > rel_tol * dt_lo:
        mid = 0.5 * (dt_lo + dt_hi)
        if is_stable(mid):
            dt_hi = mid
        else:
            dt_lo = mid
    return dt_lo
