"""Cohesion: an adhesive normal force added after the normal, tangential and rolling models.

DMT (Derjaguin, Muller & Toporov 1975; LAMMPS' `dmt`): while the grains touch, a constant pull

    F_adh = 4 pi gamma R*        (gamma: surface energy, force/length; R* = r at a wall)

so that F_adh is the pull-off force: a grain held by a weaker pull stays attached. The force is
conservative with potential U = F_adh delta_n (< 0 while touching): it enters the elastic energy
books and leaves them continuously as the contact opens. The friction and rolling caps see the
normal force without it (mu times the repulsive part).
"""
import math

import taichi as ti

from ..errors import SceneError
from .model import Param, SubModel, positive


@ti.data_oriented
class DMTCohesion(SubModel):
    """The DMT adhesion 4 pi gamma R* (`cohesion = "dmt"`, key `surface_energy`)."""

    kind = "cohesion"
    name = "dmt"
    params = (Param("pull_off_per_radius", lambda c: 4.0 * math.pi * c.surface_energy),)

    @ti.func
    def force(self, prm: ti.template(), g):
        """The cohesive part of F_n (negative: attractive) at a contact of geometry g."""
        return -prm[ti.static(self.slot["pull_off_per_radius"])] * g.r_eff

    def validate(self, contact):
        positive(contact.surface_energy, "contact.surface_energy",
                 "the surface energy gamma (force/length), e.g. surface_energy = 0.1 (cohesion = \"dmt\" needs it)")

    def pull_off(self, contact, r_eff):
        """The pull-off force 4 pi gamma R*."""
        return 4.0 * math.pi * contact.surface_energy * r_eff

    def energy(self, contact, delta_n, r_eff, wall=False):
        """U = F_adh delta_n per contact (negative while touching)."""
        return self.pull_off(contact, r_eff) * delta_n

    def lammps(self, contact, normal_words):
        """LAMMPS' `dmt E eta nu gamma` is Hertz with this pull; on a linear spring it has none."""
        if normal_words[0] != "hertz/material":
            raise SceneError("contact.cohesion = \"dmt\" on a linear spring has no LAMMPS equivalent (LAMMPS' dmt is "
                             "Hertz's law with the pull); fix: normal = \"hertz\" to export")
        return ["dmt", *normal_words[1:], contact.surface_energy]
