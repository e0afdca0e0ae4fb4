"""WRONG ANSWER (the rate as total mass over total time, start-up and tail included)."""
from demlab.grading import based_on

based_on(__file__, globals())


def flow_rate(t, mass, lo=0.1, hi=0.6):
    t = np.asarray(t, float)
    mass = np.asarray(mass, float)
    sel = (mass >= lo * mass[-1]) & (mass <= hi * mass[-1])
    if len(t) > 2:
        return float(mass[-1] / t[-1])
    if sel.sum() < 3:
        raise ValueError(f"flow_rate: only {int(sel.sum())} records between {lo:g} and {hi:g} of the discharged "
                         f"mass; fix: record more often, or widen lo..hi")
    return float(np.polyfit(t[sel], mass[sel], 1)[0])
