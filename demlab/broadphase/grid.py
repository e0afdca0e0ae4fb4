"""Cell lists (the lecture's "méthode de partition"): grains binned in square cells of side
h = largest diameter + skin, each grain tested against the grains of its own and the 8 cells around.

The cells are hashed into a table of fixed size (a power of two, about twice the number of grains),
so the domain has no edge a grain could leave and memory does not grow with a dilute scene. Only
the row is hashed: the cells of a row take consecutive buckets, so the three cells of a stencil row
are one contiguous run of the binned list (3 runs per grain, not 9 buckets). Two cells that share a
bucket are told apart by the cell coordinates stored per grain.
"""
import taichi as ti

# |x| / h beyond this would overflow the 32-bit cell coordinates: reported as a fault
MAX_CELL_COORD = 1.0e8


@ti.data_oriented
class Grid:
    name = "grid"
    on_host = False

    @ti.func
    def bucket(self, e: ti.template(), c):
        row = ti.cast(c[1], ti.u32) * ti.u32(19349663)      # odd: distinct rows, scattered offsets
        return ti.cast((ti.cast(c[0], ti.u32) + row) & ti.u32(e.C - 1), ti.i32)

    @ti.func
    def prepare(self, e: ti.template()):
        for c in range(e.C):
            if e.go_build():
                e.cell_count[c] = 0
        for i in range(e.st[e.N]):
            if e.go_build():
                q = e.x[i] / e.prm[e.H]
                if ti.abs(q[0]) < MAX_CELL_COORD and ti.abs(q[1]) < MAX_CELL_COORD:
                    c = ti.Vector([ti.cast(ti.floor(q[0]), ti.i32), ti.cast(ti.floor(q[1]), ti.i32)])
                    e.cell[i] = c
                    ti.atomic_add(e.cell_count[self.bucket(e, c)], 1)
                else:
                    e.fault(e.H_FAR, i, -1, ti.max(ti.abs(q[0]), ti.abs(q[1])))
        e.scan(e.cell_count, e.cell_start, e.C)
        for c in range(e.C):
            if e.go_build():
                e.cell_fill[c] = 0
        for i in range(e.st[e.N]):
            if e.go_build():
                b = self.bucket(e, e.cell[i])
                s = ti.atomic_add(e.cell_fill[b], 1)
                e.cell_list[e.cell_start[b] + s] = i

    @ti.func
    def visit(self, e: ti.template(), i, fill: ti.template(), base):
        cnt = 0
        ci = e.cell[i]
        for dy in range(-1, 2):
            row = ci[1] + dy
            b0 = self.bucket(e, ti.Vector([ci[0] - 1, row]))
            # buckets b0, b0+1, b0+2 (cells cx-1, cx, cx+1): one run, or two where the table wraps
            for seg in range(2):
                lo, hi = e.cell_start[b0], e.cell_start[ti.min(b0 + 3, e.C)]
                if seg == 1:
                    lo, hi = e.cell_start[0], e.cell_start[ti.max(b0 + 3 - e.C, 0)]
                for k in range(lo, hi):
                    j = e.cell_list[k]
                    if j > i:
                        cj = e.cell[j]
                        if cj[1] == row and ti.abs(cj[0] - ci[0]) <= 1 and e.near(i, j):
                            if ti.static(fill):
                                e.pair_j[base + cnt] = j
                            cnt += 1
        return cnt
