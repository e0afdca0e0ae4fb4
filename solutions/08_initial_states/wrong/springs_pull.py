"""WRONG ANSWER (the springs' gradient has the wrong sign: they pull the grain into what it overlaps)."""
from demlab.grading import based_on

based_on(__file__, globals())


def contact_potential(p, r, x_pile, r_pile, width, k_n):
    x_pile = np.asarray(x_pile, float).reshape(-1, 2)
    r_pile = np.asarray(r_pile, float)
    p = np.asarray(p, float)
    d = p - x_pile
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    delta = np.maximum(0.0, r + r_pile - dist)
    floor, left, right = max(0.0, r - p[1]), max(0.0, r - p[0]), max(0.0, p[0] + r - width)
    energy = p[1] + 0.5 * k_n * (np.sum(delta ** 2) + floor ** 2 + left ** 2 + right ** 2)
    on = delta > 0
    grad = np.array([0.0, 1.0]) + k_n * np.sum((delta[on] / dist[on])[:, None] * d[on], axis=0)
    grad -= k_n * np.array([right - left, -floor])
    return float(energy), grad
