"""WRONG ANSWER (the x and y intervals forget the skin: [x - r, x + r])."""
from demlab.grading import based_on

based_on(__file__, globals())


def sweep_and_prune(x, r, skin):
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    half = r
    lo, hi = x[:, 0] - half, x[:, 0] + half
    order = np.argsort(lo, kind="stable")
    lo_sorted = lo[order]
    end = np.searchsorted(lo_sorted, hi[order], side="left")
    out_i, out_j = [], []
    for k in range(len(order)):
        i = order[k]
        js = order[k + 1:end[k]]
        js = js[np.abs(x[js, 1] - x[i, 1]) < half[i] + half[js]]
        d = x[js] - x[i]
        cut = r[i] + r[js] + skin
        js = js[np.einsum("ij,ij->i", d, d) < cut * cut]
        out_i.append(np.full(len(js), i))
        out_j.append(js)
    if not out_i:
        return sorted_pairs([], [])
    return sorted_pairs(np.concatenate(out_i), np.concatenate(out_j))
