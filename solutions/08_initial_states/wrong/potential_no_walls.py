"""WRONG ANSWER (the potential has springs with the pile disks only: the floor and the walls hold nothing)."""
from demlab.grading import based_on

based_on(__file__, globals())


def contact_potential(p, r, x_pile, r_pile, width, k_n):
    x_pile = np.asarray(x_pile, float).reshape(-1, 2)
    r_pile = np.asarray(r_pile, float)
    p = np.asarray(p, float)
    d = p - x_pile
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    delta = np.maximum(0.0, r + r_pile - dist)
    energy = p[1] + 0.5 * k_n * np.sum(delta ** 2)
    on = delta > 0
    grad = np.array([0.0, 1.0]) - k_n * np.sum((delta[on] / dist[on])[:, None] * d[on], axis=0)
    return float(energy), grad
