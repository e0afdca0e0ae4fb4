"""Brute force: test every pair j > i (O(n^2)); the reference the others are checked against."""
import taichi as ti


@ti.data_oriented
class Brute:
    name = "brute"
    on_host = False

    @ti.func
    def prepare(self, e: ti.template()):
        pass

    @ti.func
    def visit(self, e: ti.template(), i, fill: ti.template(), base):
        """Count (fill=False) or write (fill=True, from pair slot `base`) the candidates j > i."""
        cnt = 0
        for j in range(i + 1, e.st[e.N]):
            if e.near(i, j):
                if ti.static(fill):
                    e.pair_j[base + cnt] = j
                cnt += 1
        return cnt
