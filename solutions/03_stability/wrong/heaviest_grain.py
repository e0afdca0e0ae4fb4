"""WRONG ANSWER (the heaviest grains instead of the lightest)."""
from demlab.grading import based_on

based_on(__file__, globals())


def scene_critical_dt(m, kn, kt=None, zeta=0.0, walls=True):
    m = np.sort(np.asarray(m, dtype=float))[::-1]   # the bug: heaviest first
    partners = [None] if walls else []
    if len(m) > 1:
        partners.append(m[1])
    limits = []
    for mj in partners:
        limits.append(leapfrog_limit(normal_omega(kn, m[0], mj), zeta))
        if kt is not None:
            limits.append(leapfrog_limit(tangential_omega(kt, m[0], mj), 0.0))
    return min(limits)
