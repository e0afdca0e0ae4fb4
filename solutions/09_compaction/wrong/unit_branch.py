"""WRONG ANSWER (the branch vector replaced by the unit normal: f (x) n, the length of l forgotten)."""
from demlab.grading import based_on

based_on(__file__, globals())


def stress_tensor(x, pairs, f, area):
    x = np.asarray(x, float)
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    f = np.asarray(f, float).reshape(-1, 2)
    l = x[pairs[:, 1]] - x[pairs[:, 0]]
    l = l / np.linalg.norm(l, axis=1)[:, None]
    return np.einsum("ca,cb->ab", f, l) / area
