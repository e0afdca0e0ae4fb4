"""WRONG ANSWER (the landing ignores the horizontal offset: y_j + r + r_j whenever the disks overlap in x)."""
from demlab.grading import based_on

based_on(__file__, globals())


def drop_height(xc, r, x_pile, r_pile):
    x_pile = np.asarray(x_pile, float).reshape(-1, 2)
    r_pile = np.asarray(r_pile, float)
    y = r
    dx = xc - x_pile[:, 0]
    s = r + r_pile
    hit = np.abs(dx) < s
    if np.any(hit):
        y = max(y, float(np.max(x_pile[hit, 1] + s[hit])))
    return float(y)
