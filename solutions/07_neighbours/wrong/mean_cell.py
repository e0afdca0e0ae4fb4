"""WRONG ANSWER (the cell side is the mean diameter, too small for the largest grains)."""
from demlab.grading import based_on

based_on(__file__, globals())


def grid_pairs(x, r, skin):
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    n = len(r)
    h = 2.0 * r.mean() + skin
    cell = np.floor(x / h).astype(np.int64)
    members = {}
    for k, key in enumerate(map(tuple, cell)):
        members.setdefault(key, []).append(k)
    members = {key: np.array(v) for key, v in members.items()}
    out_i, out_j = [], []
    for i in range(n):
        cx, cy = cell[i]
        for ox in (-1, 0, 1):
            for oy in (-1, 0, 1):
                js = members.get((cx + ox, cy + oy))
                if js is None:
                    continue
                js = js[js > i]
                d = x[js] - x[i]
                cut = r[i] + r[js] + skin
                js = js[np.einsum("ij,ij->i", d, d) < cut * cut]
                out_i.append(np.full(len(js), i))
                out_j.append(js)
    if not out_i:
        return sorted_pairs([], [])
    return sorted_pairs(np.concatenate(out_i), np.concatenate(out_j))
