"""Critical time step estimates for the leapfrog scheme, mode by mode.

A single oscillator x'' = -omega^2 x - 2 zeta omega x' integrated by leapfrog is stable for

    dt < (2 / omega) (sqrt(1 + zeta^2) - zeta)          (2 / omega when undamped)

The scene's fastest modes:
- normal, grain-grain:   omega^2 = k_n / m*, m* = m_i m_j / (m_i + m_j)
- normal, grain-wall:    omega^2 = k_n / m_i           (also against a fixed grain)
- tangential:            omega^2 = k_t (1/m_i + r_i^2/I_i + 1/m_j + r_j^2/I_j) = 3 k_t / m*
                         (a disk that can roll: 1/m + r^2/I = 3/m)
- rolling:               omega^2 = k_r (1/I_i + 1/I_j)
- many contacts:         omega_max^2 <= max_i sum_c k_c (1/m_i + 1/sqrt(m_i m_j)) (Gershgorin's
                         bound on grain i's row, from the contacts present at the time)
The estimate is the smallest limit over these, with the damping ratio each mode has.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .contact import damping as dmp


def leapfrog_limit(omega: float, zeta: float = 0.0) -> float:
    """Largest stable leapfrog step for one damped oscillator (angular frequency omega, ratio zeta)."""
    if omega <= 0:
        return math.inf
    return (2.0 / omega) * (math.sqrt(1.0 + zeta * zeta) - zeta)


@dataclass
class Estimate:
    dt: float
    mode: str
    omega: float
    zeta: float
    modes: dict = field(default_factory=dict)

    def __str__(self):
        return f"{self.dt:.4g} (mode {self.mode}: omega={self.omega:.4g}, zeta={self.zeta:.3g})"


def damping_of(contact):
    """(mode, coefficient) of the normal and tangential dashpots from a scene's Contact."""
    if contact.restitution is not None:
        n = (dmp.RESTITUTION, dmp.zeta_from_restitution(contact.restitution))
    elif contact.gamma_n is not None:
        n = (dmp.CONSTANT, contact.gamma_n)
    elif contact.gamma_n_mass is not None:
        n = (dmp.MASS, contact.gamma_n_mass)
    else:
        n = (dmp.NONE, 0.0)
    if contact.gamma_t is not None:
        t = (dmp.CONSTANT, contact.gamma_t)
    elif contact.gamma_t_mass is not None:
        t = (dmp.MASS, contact.gamma_t_mass)
    else:
        t = (dmp.NONE, 0.0)
    return n, t


def _mode(modes, name, k, m_eff, inv_mass_factor, dmode, coef, zeta_override=None):
    """Limit of one mode: omega^2 = k * inv_mass_factor / m_eff, damping from (dmode, coef)."""
    if k <= 0 or m_eff <= 0:
        return
    omega = math.sqrt(k * inv_mass_factor / m_eff)
    if zeta_override is not None:
        zeta = zeta_override
    else:
        g = dmp.gamma_host(dmode, coef, m_eff, k)
        zeta = g * inv_mass_factor / (2.0 * m_eff * omega) if dmode != dmp.NONE else 0.0
    dt = leapfrog_limit(omega, zeta)
    if name not in modes or dt < modes[name][0]:
        modes[name] = (dt, omega, zeta)


def critical_dt(scene, pairs=None) -> Estimate:
    """Estimate the critical leapfrog step of a scene (see the module docstring).

    pairs: optional (m, 2) array of grains in contact now, for the many-contacts bound."""
    c = scene.contact
    m, r = scene.m, scene.r
    inertia = scene.inertia
    free = ~scene.fixed
    (dn_mode, dn_coef), (dt_mode, dt_coef) = damping_of(c)
    zeta_n = dn_coef if dn_mode == dmp.RESTITUTION else None
    mf = m[free] if free.any() else m
    mmin, mmax = float(mf.min()), float(mf.max())
    modes: dict = {}
    # candidate reduced masses: the lightest and the heaviest pairs, and grain against wall/fixed grain
    pair_m = [mmin / 2.0, mmax / 2.0] if scene.n - int(scene.fixed.sum()) >= 2 else []
    wall_m = [mmin, mmax] if (scene.walls or scene.fixed.any()) else []
    if scene.n >= 2 and not pair_m:
        wall_m = [mmin, mmax]
    for me in pair_m:
        _mode(modes, "normal pair", c.kn, me, 1.0, dn_mode, dn_coef, zeta_n)
    for me in wall_m:
        _mode(modes, "normal wall", c.kn, me, 1.0, dn_mode, dn_coef, zeta_n)
    if c.friction:
        for me in pair_m + wall_m:
            _mode(modes, "tangential", c.kt, me, 3.0, dt_mode, dt_coef)
    if c.rolling:
        imin = float(inertia[free].min()) if free.any() else float(inertia.min())
        rmin = float(r.min())
        kr = c.k_roll if c.k_roll is not None else (c.kt if c.friction else c.kn) * (rmin / 2.0) ** 2
        _mode(modes, "rolling", kr, imin / 2.0, 1.0, dmp.NONE, 0.0)
    if pairs is not None and len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        inv = np.where(scene.fixed, 0.0, 1.0 / m)
        off = np.sqrt(inv[i] * inv[j])
        row = np.zeros(scene.n)
        np.add.at(row, i, inv[i] + off)
        np.add.at(row, j, inv[j] + off)
        g = int(np.argmax(row))
        if row[g] > 0:
            # one stiffness per contact: the stiffer of the normal and the (3x) tangential mode
            k = max(c.kn, 3.0 * c.kt if c.friction else 0.0)
            omega = math.sqrt(k * row[g])
            zeta = zeta_n if zeta_n is not None else 0.0
            modes["many contacts"] = (leapfrog_limit(omega, zeta), omega, zeta)
    if not modes:
        return Estimate(math.inf, "none (a single free grain: no contact can form)", 0.0, 0.0, {})
    name = min(modes, key=lambda k: modes[k][0])
    dt, omega, zeta = modes[name]
    return Estimate(dt, name, omega, zeta, {k: v[0] for k, v in modes.items()})
