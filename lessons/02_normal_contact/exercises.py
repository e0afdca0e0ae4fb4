"""Lesson 2 — Normal contact: a spring and a dashpot (« ressort et amortisseur »).

Two grains touch when their overlap is negative:

    delta_n = |x_i - x_j| - r_i - r_j        (< 0 in contact, "l'interpénétration")

and the lecture's regularised contact pushes them apart with a linear spring k_n and a viscous
dashpot gamma_n (force per velocity):

    F_n = -k_n delta_n - gamma_n d(delta_n)/dt          (positive: repulsive)

With the reduced mass m* = m_i m_j / (m_i + m_j) (m_i against a wall) this is a damped
oscillator: omega_0 = sqrt(k_n / m*), damping ratio zeta = gamma_n / (2 sqrt(m* k_n)).
"""
import math

import taichi as ti

from demlab.grading import exercise


@exercise
@ti.data_oriented
class SpringDashpot:
    """The normal force model the engine calls at every contact (in place of its own)."""

    name = "student_spring_dashpot"

    @ti.func
    def force(self, delta_n, ddelta_n_dt, kn, gamma_n):
        """delta_n: overlap (length, < 0 in contact); ddelta_n_dt: its rate of change (> 0 while
        the grains move apart); kn: stiffness; gamma_n: dashpot coefficient (force per velocity).
        Returns F_n, positive when it pushes the grains apart."""
        raise NotImplementedError("F_n = -kn delta_n - gamma_n ddelta_n_dt (the dashpot opposes the relative velocity)")


def damping_ratio(e):
    """The damping ratio zeta that gives the restitution coefficient e (0 < e <= 1).

    Inverting e = exp(-pi zeta / sqrt(1 - zeta^2)) gives zeta = -ln e / sqrt(pi^2 + ln^2 e)."""
    raise NotImplementedError("zeta = -ln(e) / sqrt(pi^2 + ln(e)^2)")


def dashpot_coefficient(e, m_eff, kn):
    """gamma_n (force per velocity) that gives the restitution e for reduced mass m_eff and stiffness kn."""
    raise NotImplementedError("gamma_n = 2 zeta sqrt(m* kn), with zeta = damping_ratio(e)")


def contact_duration(kn, m_eff, zeta):
    """Duration of a collision with the linear spring-dashpot: half a period of the damped
    oscillator, t_c = pi / (omega_0 sqrt(1 - zeta^2))."""
    raise NotImplementedError("omega_0 = sqrt(kn / m_eff); the damped oscillator turns at omega_0 sqrt(1 - zeta^2)")


def stiffness_for_overlap(v_impact, m_eff, diameter, fraction):
    """The stiffness kn for which an elastic impact at speed v_impact overlaps by at most
    fraction * diameter (the lecture's rule: keep the overlap small against the diameter).

    Energy: m* v^2 / 2 = kn delta_max^2 / 2."""
    raise NotImplementedError("delta_max = v sqrt(m*/kn); solve delta_max = fraction * diameter for kn")
