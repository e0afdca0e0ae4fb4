"""A new contact law is one file plus one registry line: this file is that file.

`Stiffening` below is a normal law written here, F_n = k_n delta sqrt(delta / R*) (a spring that
stiffens with the overlap), registered under a name of its own and run by `demlab run` from a
scene file. Nothing else is told about it: the engine compiles it, the energy books use its
energy, the time-step estimate its stiffness at the overlap the scene can reach. The checks use
formulas written here: the elastic energy 2/5 k_n delta^(5/2) / sqrt(R*), the impact overlap that
energy gives, and the leapfrog limit 2 / omega.
"""
import json
import math

import pytest
import taichi as ti

from demlab.cli import main
from demlab.contact import register
from demlab.contact.model import Param, SubModel, positive
from demlab.contact.registry import MODELS


@ti.data_oriented
class Stiffening(SubModel):
    kind, name = "normal", "stiffening_test_law"
    params = (Param("kn", lambda c: c.kn),)

    @ti.func
    def evaluate(self, prm: ti.template(), g, dashpot: ti.template()):
        delta = ti.max(-g.delta_n, 0.0)
        kn = prm[ti.static(self.slot["kn"])]
        return kn * delta * ti.sqrt(delta / g.r_eff), 0.0        # F_n, nothing dissipated (elastic)

    def validate(self, contact):
        positive(contact.kn, "contact.kn", "e.g. kn = 1.0e5")

    def stiffness(self, contact, r_eff, overlap, wall=False):
        return 1.5 * contact.kn * (overlap / r_eff) ** 0.5

    def energy(self, contact, delta_n, r_eff, wall=False):
        return 0.4 * contact.kn * (-delta_n).clip(0.0) ** 2.5 / r_eff ** 0.5

    def reachable_overlap(self, contact, r_eff, m_eff, speed, wall=False):
        return (1.25 * m_eff * speed ** 2 * r_eff ** 0.5 / contact.kn) ** 0.4

    def zeta_from_restitution(self, e):
        raise NotImplementedError("an elastic law")


@pytest.fixture
def registered():
    register(Stiffening)                      # the one registry line
    yield
    del MODELS["normal"][Stiffening.name]


SCENE = """
[particles]
x = [[0.0, 0.6], [3.0, 0.6]]
r = [0.5, 0.5]
v = [[0.0, -2.0], [0.0, -1.0]]
[contact]
normal = "stiffening_test_law"
kn = 1.0e5
[[walls]]
point = [0.0, 0.0]
normal = [0.0, 1.0]
[[walls]]
point = [0.0, 3.0]
normal = [0.0, -1.0]
[run]
dt_factor = 0.1
duration = 1.0
"""


def test_a_law_written_here_runs_through_demlab_run_with_its_books_and_its_time_step(registered, tmp_path):
    (tmp_path / "scene.toml").write_text(SCENE)
    assert main(["run", str(tmp_path / "scene.toml"), "--out", str(tmp_path / "out")]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    r, m, kn = 0.5, math.pi * 0.25, 1.0e5
    # the estimate: the stiffest contact is a pair of these grains (R* = r / 2, m* = m / 2) at the
    # overlap the estimate allows for: an impact of the lightest grain (mass m, conservatively) at
    # twice the fastest grain's speed
    reach = (1.25 * m * 4.0 ** 2 * (r / 2) ** 0.5 / kn) ** 0.4
    omega = math.sqrt(1.5 * kn * math.sqrt(reach / (r / 2)) / (m / 2))
    assert summary["dt_crit"] == pytest.approx(2.0 / omega, rel=1e-9)
    assert summary["dt_crit_mode"] == "normal pair"
    # the books: the grains bounced between the walls for a second; kinetic + elastic (this law's
    # energy) is what they started with, up to the leapfrog's O(dt^2)
    assert summary["steps"] > 100 and summary["dissipated_energy"] == 0.0
    e0 = 0.5 * m * (2.0 ** 2 + 1.0 ** 2)
    assert summary["kinetic_energy"] + summary["elastic_energy"] == pytest.approx(e0, rel=1e-3)


def test_an_unregistered_name_lists_the_known_ones(tmp_path, capsys):
    (tmp_path / "scene.toml").write_text(SCENE)
    assert main(["run", str(tmp_path / "scene.toml"), "--out", str(tmp_path / "out")]) != 0
    err = capsys.readouterr().err
    assert "contact.normal = 'stiffening_test_law' is not a known normal model" in err
    assert "'hertz', 'hooke'" in err
