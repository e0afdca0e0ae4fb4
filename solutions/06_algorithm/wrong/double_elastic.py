"""WRONG ANSWER (every pair's elastic energy counted twice: j over all grains)."""
from demlab.grading import based_on

based_on(__file__, globals())


def energies(x, v, r, m, kn, L):
    x = np.asarray(x, float)
    v = np.asarray(v, float)
    kinetic = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", v, v)))
    elastic = 0.0
    n = len(r)
    for i in range(n):
        for j in range(n):
            if j == i:
                continue
            dn = np.sqrt((x[j] - x[i]) @ (x[j] - x[i])) - r[i] - r[j]
            if dn < 0.0:
                elastic += 0.5 * kn * dn * dn
    dw = wall_overlaps(x, r, L)
    elastic += 0.5 * kn * float(np.sum(np.minimum(dw, 0.0) ** 2))
    return {"kinetic": kinetic, "elastic": elastic}
