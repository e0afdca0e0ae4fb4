"""WRONG ANSWER (rows 2 r apart, a shifted square lattice: each disk touches only its 2 row neighbours)."""
from demlab.grading import based_on

based_on(__file__, globals())


def hex_lattice(radius, box):
    x0, y0, x1, y1 = box
    r = float(radius)
    pts = []
    k = 0
    while y0 + r + k * 2 * r <= y1 - r + 1e-12:
        y = y0 + r + k * 2 * r
        xs = np.arange(x0 + r + (k % 2) * r, x1 - r + 1e-12, 2 * r)
        pts.extend((xx, y) for xx in xs)
        k += 1
    return np.array(pts, float).reshape(-1, 2)
