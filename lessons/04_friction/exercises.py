"""Lesson 4 — Friction: the tangential spring and Coulomb's slip (« frottement de Coulomb »).

At a contact the tangential force follows an incremental spring k_t, capped by Coulomb:

    delta_t += du_t                          (tangential displacement of the contact points this step)
    F_t = -k_t delta_t - gamma_t v_t         (trial force: the contact sticks)
    if |F_t| > mu F_n:                       (it slides: « glissement »)
        F_t = sign(F_t) mu F_n
        delta_t = -(F_t + gamma_t v_t) / k_t     (the spring is held at the bound)

Without a normal force (F_n <= 0) there is no friction. The engine resets delta_t when the
contact opens. The friction force also turns the grain: its torque is r F_t.
"""
import math

import taichi as ti

from demlab.grading import exercise


@exercise
@ti.data_oriented
class CoulombSpring:
    """The tangential model the engine calls at every contact, at every step."""

    name = "student_coulomb_spring"

    @ti.func
    def update(self, delta_t, du_t, v_t, f_n, kt, gamma_t, mu):
        """delta_t: spring elongation before the step; du_t: tangential displacement of this step;
        v_t: relative tangential velocity; f_n: normal force (> 0 pushes apart); kt, gamma_t, mu:
        stiffness, dashpot, friction coefficient. Returns (F_t, new delta_t)."""
        ft = 0.0
        d_new = 0.0
        raise NotImplementedError("a tangential spring that slips: it stretches with the contact's tangential motion until its force reaches the Coulomb bound")
        return ft, d_new


def sliding_on_incline(theta, mu, r, g=9.81):
    """A disk of radius r on an incline at angle theta (radians) that slides (mu < tan(theta)/3):
    returns (a, alpha), the acceleration of its centre down the slope and the magnitude of its
    angular acceleration."""
    raise NotImplementedError("a sliding disk feels the whole kinetic friction, which slows its centre and spins it")


def oblique_impact(v_n, v_t, e, mu):
    """A disk (not spinning) hits a wall with normal speed v_n and tangential speed v_t; rigid-body
    prediction with restitution e and friction mu. Returns (dv_t, domega_r): how much the
    tangential speed drops and how much r |omega| grows.

    The normal impulse is J_n = m (1 + e) v_n. If the contact slides all through the impact
    (v_t > 3 mu (1 + e) v_n) friction gives the impulse mu J_n; otherwise the contact point
    stops sliding and the disk leaves rolling (v_t' = r |omega'|)."""
    raise NotImplementedError("during the impact friction acts as an impulse, at most mu times the normal impulse")
