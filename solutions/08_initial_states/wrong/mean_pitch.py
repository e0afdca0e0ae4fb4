"""WRONG ANSWER (grid pitch = the mean diameter: large grains overlap)."""
from demlab.grading import based_on

based_on(__file__, globals())


def grid_packing(r, box):
    r = np.asarray(r, float)
    x0, y0, x1, y1 = box
    d = 2.0 * r.mean()
    nx = int(math.floor((x1 - x0) / d + 1e-12))
    ny = int(math.floor((y1 - y0) / d + 1e-12))
    if nx * ny < len(r):
        raise ValueError(f"the box holds {nx} x {ny} = {nx * ny} sites of pitch {d:g}, fewer than the "
                         f"{len(r)} grains; fix: a larger box, or fewer grains")
    k = np.arange(len(r))
    return np.stack([x0 + d / 2 + (k % nx) * d, y0 + d / 2 + (k // nx) * d], axis=1)
