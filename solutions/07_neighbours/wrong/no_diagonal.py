"""WRONG ANSWER (only the 4 side cells (a plus shape) are visited, not the diagonal ones)."""
from demlab.grading import based_on

based_on(__file__, globals())


def grid_pairs(x, r, skin):
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    n = len(r)
    h = 2.0 * r.max() + skin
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
                if ox != 0 and oy != 0:
                    continue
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


@exercise
@ti.data_oriented
class GridSearch(GridSearch):
    @ti.func
    def visit(self, e: ti.template(), i, fill: ti.template(), base):
        cnt = 0
        ci = e.cell[i]
        for o in range(9):
            ox, oy = o % 3 - 1, o // 3 - 1
            c = ci + ti.Vector([ox, oy])
            b = self.bucket(e, c)
            for k in range(e.cell_start[b], e.cell_start[b + 1]):
                j = e.cell_list[k]
                cj = e.cell[j]
                if ox * oy == 0 and j > i and cj[0] == c[0] and cj[1] == c[1]:
                    if e.near(i, j):
                        if ti.static(fill):
                            e.pair_j[base + cnt] = j
                        cnt += 1
        return cnt
