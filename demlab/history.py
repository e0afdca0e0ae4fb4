"""Contact history that survives a rebuild of the neighbour list: the numbers the contact law
keeps per pair (its `history` names: the tangential spring delta_t, the rolling angle theta_r,
...). Before a rebuild they are saved with the old list; each new pair (i, j) then looks for j in
grain i's old row and takes its history over. A pair that was not listed before starts at zero.
A law without history allocates none of this.
"""
import taichi as ti


def allocate(e, P):
    """The history fields of P pairs, one per name the law declares: (those every step reads,
    those only a rebuild reads). e.pair_hist[k] / e.old_hist[k] hold history name k."""
    names = e.law.history_names
    e.pair_hist = [ti.field(e.fp) for _ in names]
    e.old_hist = [ti.field(e.fp) for _ in names]
    hot, cold = list(e.pair_hist), list(e.old_hist)
    if e.cfg.rolling:
        e.pmr = ti.field(e.fp)      # the rolling moment of the step, for the gather
        hot.append(e.pmr)
    return hot, cold


@ti.func
def save(e: ti.template(), q):
    for m in ti.static(range(len(e.pair_hist))):
        e.old_hist[m][q] = e.pair_hist[m][q]


@ti.func
def save_list(e: ti.template()):
    """Keep the current list (rows and history) as the old one, before a new list is written."""
    for i in range(e.st[e.N] + 1):
        if e.go_build():
            e.old_start[i] = e.nb_start[i]
    for q in range(e.st[e.NPAIRS]):
        if e.go_build():
            e.old_j[q] = e.pair_j[q]
            save(e, q)


@ti.func
def transfer(e: ti.template(), q, i, j):
    if ti.static(len(e.pair_hist) > 0):
        found = -1
        for k in range(e.old_start[i], e.old_start[i + 1]):
            if e.old_j[k] == j:
                found = k
        # no select(): both of its branches are read, and old_hist[m][-1] is out of bounds
        for m in ti.static(range(len(e.pair_hist))):
            e.pair_hist[m][q] = 0.0
            if found >= 0:
                e.pair_hist[m][q] = e.old_hist[m][found]
