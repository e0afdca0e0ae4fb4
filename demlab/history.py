"""Contact history that survives a rebuild of the neighbour list: the tangential spring delta_t
(and the rolling angle) of each pair. Before a rebuild the springs are saved with the old list;
each new pair (i, j) then looks for j in grain i's old row and takes its spring over. A pair that
was not listed before starts at zero. Frictionless scenes allocate none of this.
"""
import taichi as ti


def allocate(e, P):
    """The history fields of P pairs: (those every step reads, those only a rebuild reads)."""
    hot, cold = [], []
    if e.cfg.friction:
        e.pair_dt, e.old_dt = ti.field(e.fp), ti.field(e.fp)
        hot.append(e.pair_dt)
        cold.append(e.old_dt)
    if e.cfg.rolling:
        e.pair_dr, e.old_dr, e.pmr = ti.field(e.fp), ti.field(e.fp), ti.field(e.fp)
        hot += [e.pair_dr, e.pmr]
        cold.append(e.old_dr)
    return hot, cold


@ti.func
def save(e: ti.template(), q):
    if ti.static(e.cfg.friction):
        e.old_dt[q] = e.pair_dt[q]
    if ti.static(e.cfg.rolling):
        e.old_dr[q] = e.pair_dr[q]


@ti.func
def save_list(e: ti.template()):
    """Keep the current list (rows and springs) as the old one, before a new list is written."""
    for i in range(e.st[e.N] + 1):
        if e.go_build():
            e.old_start[i] = e.nb_start[i]
    for q in range(e.st[e.NPAIRS]):
        if e.go_build():
            e.old_j[q] = e.pair_j[q]
            save(e, q)


@ti.func
def transfer(e: ti.template(), q, i, j):
    if ti.static(e.cfg.friction or e.cfg.rolling):
        found = -1
        for k in range(e.old_start[i], e.old_start[i + 1]):
            if e.old_j[k] == j:
                found = k
        # no select(): both of its branches are read, and old_dt[-1] is out of bounds
        if ti.static(e.cfg.friction):
            e.pair_dt[q] = 0.0
            if found >= 0:
                e.pair_dt[q] = e.old_dt[found]
        if ti.static(e.cfg.rolling):
            e.pair_dr[q] = 0.0
            if found >= 0:
                e.pair_dr[q] = e.old_dr[found]
