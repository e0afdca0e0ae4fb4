"""Lesson 3 — Time step and stability (« pas de temps critique »).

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
    raise NotImplementedError("(2 / omega) (sqrt(1 + zeta^2) - zeta)")


def normal_omega(kn, m_i, m_j=None):
    """Angular frequency of the normal contact mode between grains of masses m_i and m_j
    (m_j = None: grain i against a wall or a fixed grain)."""
    raise NotImplementedError("omega = sqrt(kn / m*), with m* the reduced mass (m_i alone against a wall)")


def tangential_omega(kt, m_i, m_j=None):
    """Angular frequency of the tangential (sliding + rolling) mode of two disks (or disk-wall)."""
    raise NotImplementedError("a disk's contact point has inverse mass 1/m + r^2/I = 3/m: omega_t = sqrt(3 kt / m*)")


def scene_critical_dt(m, kn, kt=None, zeta=0.0, walls=True):
    """Critical leapfrog step of a scene of disks with masses m (array): the smallest limit over
    the normal mode of the two lightest grains, the normal mode of the lightest grain against a
    wall (if walls), and the same two for the tangential mode if kt is given (undamped).
    zeta: damping ratio of the normal contacts."""
    raise NotImplementedError("sort the masses; use normal_omega, tangential_omega and leapfrog_limit")


def find_threshold(is_stable, dt_lo, dt_hi, rel_tol=1e-3):
    """Bisection for the blow-up threshold: is_stable(dt_lo) is True and is_stable(dt_hi) is
    False; return a stable dt within rel_tol (relative) of the threshold."""
    raise NotImplementedError("halve [dt_lo, dt_hi] while (dt_hi - dt_lo) > rel_tol * dt_lo, keeping is_stable(dt_lo) True")
