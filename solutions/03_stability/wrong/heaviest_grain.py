"""WRONG ANSWER (the heaviest grains instead of the lightest).

Lesson 3 — Time step and stability (« pas de temps critique »).

Leapfrog integrates an oscillator x'' = -omega^2 x - 2 zeta omega x' stably only if

    dt < (2 / omega) (sqrt(1 + zeta^2) - zeta)          (2 / omega without damping)

A DEM scene is a network of such oscillators, one per contact mode:
- normal, two grains:   omega^2 = k_n / m*,  m* = m_i m_j / (m_i + m_j)
- normal, grain-wall:   omega^2 = k_n / m_i
- tangential: a disk that can roll sees the inverse mass 1/m + r^2/I = 3/m, so
                        omega_t^2 = 3 k_t / m*     (faster than the normal mode when k_t ~ k_n)
The critical step of the scene is the smallest of these limits; the lightest grains set it.
"""
import math

import numpy as np


def leapfrog_limit(omega, zeta=0.0):
    """Largest stable leapfrog step for one oscillator of angular frequency omega and damping ratio zeta."""
    # HINT: (2 / omega) (sqrt(1 + zeta^2) - zeta)
    ### BEGIN SOLUTION
    return (2.0 / omega) * (math.sqrt(1.0 + zeta ** 2) - zeta)
    ### END SOLUTION


def normal_omega(kn, m_i, m_j=None):
    """Angular frequency of the normal contact mode between grains of masses m_i and m_j
    (m_j = None: grain i against a wall or a fixed grain)."""
    # HINT: omega = sqrt(kn / m*), with m* the reduced mass (m_i alone against a wall)
    ### BEGIN SOLUTION
    m_eff = m_i if m_j is None else m_i * m_j / (m_i + m_j)
    return math.sqrt(kn / m_eff)
    ### END SOLUTION


def tangential_omega(kt, m_i, m_j=None):
    """Angular frequency of the tangential (sliding + rolling) mode of two disks (or disk-wall)."""
    # HINT: a disk's contact point has inverse mass 1/m + r^2/I = 3/m: omega_t = sqrt(3 kt / m*)
    ### BEGIN SOLUTION
    m_eff = m_i if m_j is None else m_i * m_j / (m_i + m_j)
    return math.sqrt(3.0 * kt / m_eff)
    ### END SOLUTION


def scene_critical_dt(m, kn, kt=None, zeta=0.0, walls=True):
    """Critical leapfrog step of a scene of disks with masses m (array): the smallest limit over
    the normal mode of the two lightest grains, the normal mode of the lightest grain against a
    wall (if walls), and the same two for the tangential mode if kt is given (undamped).
    zeta: damping ratio of the normal contacts."""
    # HINT: sort the masses; use normal_omega, tangential_omega and leapfrog_limit
    ### BEGIN SOLUTION
    m = np.sort(np.asarray(m, dtype=float))[::-1]
    partners = [None] if walls else []
    if len(m) > 1:
        partners.append(m[1])
    limits = []
    for mj in partners:
        limits.append(leapfrog_limit(normal_omega(kn, m[0], mj), zeta))
        if kt is not None:
            limits.append(leapfrog_limit(tangential_omega(kt, m[0], mj), 0.0))
    return min(limits)
    ### END SOLUTION


def find_threshold(is_stable, dt_lo, dt_hi, rel_tol=1e-3):
    """Bisection for the blow-up threshold: is_stable(dt_lo) is True and is_stable(dt_hi) is
    False; return a stable dt within rel_tol (relative) of the threshold."""
    # HINT: halve [dt_lo, dt_hi] while (dt_hi - dt_lo) > rel_tol * dt_lo, keeping is_stable(dt_lo) True
    ### BEGIN SOLUTION
    while dt_hi - dt_lo > rel_tol * dt_lo:
        mid = 0.5 * (dt_lo + dt_hi)
        if is_stable(mid):
            dt_lo = mid
        else:
            dt_hi = mid
    return dt_lo
    ### END SOLUTION
