"""WRONG ANSWER (the strong network cut at the median force, not the mean)."""
from demlab.grading import based_on

based_on(__file__, globals())


def strong_network(fn):
    fn = np.asarray(fn, float)
    strong = fn > np.median(fn)
    return float(np.mean(strong)), float(fn[strong].sum() / fn.sum())
