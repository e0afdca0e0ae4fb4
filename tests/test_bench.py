"""The benchmark scene ships with the package: a fresh install (no checkout beside it) can build it
and time it against LAMMPS."""
import numpy as np
import pytest

from demlab import bench
from demlab.export.lammps import lammps_available


def test_packaged_benchmark_scene_is_the_settled_pile():
    s = bench.settled_scene(tiles=1, steps=10)
    assert s.n == 10000
    assert 0.4 - 1e-9 <= s.r.min() and s.r.max() <= 0.6 + 1e-9          # diameters 0.8 to 1.2
    # settled under its weight: grains press into the walls and the floor by less than 2 % of a
    # diameter (k_n = 1e5, a column about 80 grains tall), never beyond
    gap = 0.02
    assert np.all(s.x[:, 0] - s.r >= -gap) and np.all(s.x[:, 0] + s.r <= bench.W_TILE + gap)
    assert np.all(s.x[:, 1] - s.r >= -gap) and s.x[:, 1].max() > 60.0
    four = bench.settled_scene(tiles=4, steps=10)
    assert four.n == 40000
    np.testing.assert_allclose(four.x[30000:], s.x + [3 * bench.W_TILE, 0.0])
    assert max(w.point[0] for w in four.walls if w.normal[0] < 0) == pytest.approx(4 * bench.W_TILE)


def test_lammps_peer_runs_the_packaged_scene():
    if lammps_available() is None:
        pytest.skip("LAMMPS (lmp) is not on PATH: apt-get install -y lammps")
    row = bench.time_lammps(tiles=1, steps=20, ranks=1)
    assert "error" not in row, row
    assert row["n"] == 10000 and row["steps"] == 20 and row["particle_steps_per_s"] > 0
