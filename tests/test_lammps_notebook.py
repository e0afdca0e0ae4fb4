"""examples/lammps_bridge.ipynb runs top to bottom: the same scene in demlab and LAMMPS, with timings.

The notebook's own cells check the physics (compare()'s tolerances against LAMMPS, the restitution
damping recomputed by hand); here we execute it and read back what it printed."""
import os
import re

import nbformat
import pytest
from nbclient import NotebookClient

from demlab.export import lammps as L

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NOTEBOOK = os.path.join(ROOT, "examples", "lammps_bridge.ipynb")


def _stdout(nb) -> str:
    return "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                   if o.get("output_type") == "stream" and o.get("name") == "stdout")


@pytest.mark.slow
def test_lammps_bridge_notebook_runs():
    if L.lammps_available() is None:
        pytest.skip("LAMMPS (lmp) is not on PATH: apt-get install -y lammps to run examples/lammps_bridge.ipynb")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    # a fresh kernel: the notebook sets DEMLAB_THREADS=1 before Taichi starts
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": os.path.dirname(NOTEBOOK)}}).execute()
    out = _stdout(nb)
    assert "all within tolerance: True" in out
    # the restitution damping recomputed by hand equals what the deck says, for every type pair and wall
    eta = re.findall(r"^(?:types \d-\d|wall-type \d)\s+\S+\s+(\S+)\s+(\S+)$", out, re.M)
    assert len(eta) == 5 and all(a == b for a, b in eta)
    # the analytic e = 0.5 (zeta = -ln e / sqrt(pi^2 + ln^2 e)), independently of the code under test
    for case in ("impact", "wall_bounce"):
        (line,) = [ln for ln in out.splitlines() if ln.startswith(case + " ")]
        dem, lam = (float(w) for w in line.split()[-6:-4])
        assert abs(dem - 0.5) < 0.005 and abs(lam - 0.5) < 0.005, line
    # a timing row for each code and core count of both scenes
    rows = re.findall(r"^(settle_slice|settled_10k)\s+\d+\s+(demlab|LAMMPS)\s+(\d)\s+([0-9.e+]+)", out, re.M)
    assert sorted((s, c, p) for s, c, p, _ in rows) == sorted(
        (s, c, p) for s in ("settle_slice", "settled_10k") for c, p in (("demlab", "1"), ("LAMMPS", "1"), ("LAMMPS", "2")))
    assert all(float(v) > 0 for *_, v in rows)
    assert not os.path.exists(re.search(r"work folder: (\S+)", out).group(1))   # it cleaned up after itself
