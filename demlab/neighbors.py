"""The Verlet list: pairs that may touch before the next rebuild, refreshed every n_v steps or as
soon as a grain has moved more than skin/2 since the last rebuild (then no contact can be missed).

Layout (compressed rows, every pair once, owner = the smaller index):
    nb_start[i] .. nb_start[i+1]   the pairs owned by grain i, partners pair_j sorted ascending
    inc_start[i] .. inc_start[i+1] every pair grain i is in: +(q+1) as owner, -(q+1) as partner,
                                   in ascending q, so each grain sums its forces in a fixed order.
A full list is not an error: the count is reported (halt OVERFLOW with the size needed) and the
host reallocates outside the compiled loop, then resumes the same step (as JAX-MD does).
"""
import taichi as ti

from . import history


def allocate(e, fb, N, P):
    fp = e.fp
    e.nb_start, e.old_start, e.inc_start = ti.field(ti.i32), ti.field(ti.i32), ti.field(ti.i32)
    fb.dense(ti.i, N + 1).place(e.nb_start, e.old_start, e.inc_start)
    e.nb_count, e.jcount, e.jfill = ti.field(ti.i32), ti.field(ti.i32), ti.field(ti.i32)
    fb.dense(ti.i, N).place(e.nb_count, e.jcount, e.jfill)
    e.pair_i, e.pair_j, e.old_j = ti.field(ti.i32), ti.field(ti.i32), ti.field(ti.i32)
    e.pf = ti.Vector.field(2, fp)
    e.pft, e.pfn, e.parm = ti.field(fp), ti.field(fp), ti.field(fp)
    fb.dense(ti.i, P).place(e.pair_i, e.pair_j, e.old_j, e.pf, e.pft, e.pfn, e.parm)
    if e.cfg.energy:
        e.pdiss = ti.field(ti.f64)
        fb.dense(ti.i, P).place(e.pdiss)
    history.allocate(e, fb, P)
    e.inc = ti.field(ti.i32)
    fb.dense(ti.i, 2 * P).place(e.inc)


@ti.func
def rebuild(e: ti.template()):
    """Neighbour list from the current positions, by the engine's in-kernel broad phase."""
    n = e.st[e.N]
    history.save_list(e)    # its springs are handed over to the new list
    e.bp.prepare(e)
    for i in range(n):
        if e.go_build():
            e.nb_count[i] = e.bp.visit(e, i, False, 0)
    e.scan(e.nb_count, e.nb_start, n)
    if e.go_build():
        total = e.nb_start[n]
        if total > e.P:
            e.st[e.OVF] = total
            e.st[e.HALT] = e.H_OVERFLOW   # the host grows the list and resumes this step
    for i in range(n):
        if e.go_build():
            e.bp.visit(e, i, True, e.nb_start[i])
    finish(e)


@ti.func
def _sort_segment(a: ti.template(), lo, hi, by_abs: ti.template()):
    """Insertion sort of a[lo:hi] (by |a| when by_abs); rows are short (a few partners)."""
    for k in range(lo + 1, hi):
        v = a[k]
        kv = ti.abs(v) if ti.static(by_abs) else v
        m = k - 1
        while m >= lo:
            km = ti.abs(a[m]) if ti.static(by_abs) else a[m]
            if km > kv:
                a[m + 1] = a[m]
                m -= 1
            else:
                break
        a[m + 1] = v


@ti.func
def finish(e: ti.template()):
    """Given nb_start and pair_j (any order within a row): sort the rows, hand over the springs,
    build the incident list, and reset the displacement bookkeeping."""
    n = e.st[e.N]
    for i in range(n):
        if e.go_build():
            _sort_segment(e.pair_j, e.nb_start[i], e.nb_start[i + 1], False)
            for q in range(e.nb_start[i], e.nb_start[i + 1]):
                e.pair_i[q] = i
                history.transfer(e, q, i, e.pair_j[q])
            e.jcount[i] = 0
            e.jfill[i] = 0
    total = e.nb_start[n]
    for q in range(total):
        if e.go_build():
            ti.atomic_add(e.jcount[e.pair_j[q]], 1)
    for i in range(n):
        if e.go_build():
            e.jcount[i] += e.nb_start[i + 1] - e.nb_start[i]
    e.scan(e.jcount, e.inc_start, n)
    for i in range(n):
        if e.go_build():
            base = e.inc_start[i]
            for k in range(e.nb_start[i + 1] - e.nb_start[i]):
                e.inc[base + k] = e.nb_start[i] + k + 1
    for q in range(total):
        if e.go_build():
            j = e.pair_j[q]
            s = ti.atomic_add(e.jfill[j], 1)
            e.inc[e.inc_start[j] + (e.nb_start[j + 1] - e.nb_start[j]) + s] = -(q + 1)
    for i in range(n):
        if e.go_build():
            _sort_segment(e.inc, e.inc_start[i] + e.nb_start[i + 1] - e.nb_start[i], e.inc_start[i + 1], True)
            e.x_ref[i] = e.x[i]
    if e.go_build():
        e.st[e.NPAIRS] = total
        e.st[e.MOVED] = 0
        e.st[e.LAST] = e.st[e.STEP] + e.st[e.STAGE]   # the step whose forces this list serves
        e.st[e.NBUILD] += 1
        e.st[e.NEED] = 0
        e.st[e.FORCE] = 0
