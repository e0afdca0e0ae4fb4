"""Lesson 10 -- granular scenes: silo discharge, arching, force chains, avalanches.

What you measure in a granular simulation, with the tools of a physicist:

- the discharge rate of a silo (débit de vidange): steady while the silo empties, and in 2D
  Beverloo's law W = C sqrt(g) (D - k d)^(3/2) for an orifice D and grains of diameter d (per unit
  areal density), k of order 1 to 3: near the edges of the orifice grains do not pass;
- force chains (chaînes de forces): the contacts carrying more than the mean force form the
  "strong network"; they carry most of the load;
- the angle of repose of a heap (angle de talus): the slope of its free surface.
"""
import math

import numpy as np


def flow_rate(t, mass, lo=0.1, hi=0.6):
    """Steady discharge rate (mass per time) from a record of the discharged mass against time.

    t (k,), mass (k,): increasing. Fit a straight line (least squares) to the records taken while
    the discharged mass lies between lo and hi of its final value (the start-up transient and the
    emptying tail left out), and return its slope.
    Raise ValueError when fewer than 3 records lie in that range.
    """
    t = np.asarray(t, float)
    mass = np.asarray(mass, float)
    # HINT: the steady part of a discharge is a straight line of mass against time
    # HINT 2: keep only the records between fractions lo and hi of the final mass, and fit a line
    # HINT 3: select lo * mass[-1] <= mass <= hi * mass[-1]; np.polyfit(t, mass, 1)[0] is the slope.
    ### BEGIN SOLUTION
    sel = (mass >= lo * mass[-1]) & (mass <= hi * mass[-1])
    if sel.sum() < 3:
        raise ValueError(f"flow_rate: only {int(sel.sum())} records between {lo:g} and {hi:g} of the discharged "
                         f"mass; fix: record more often, or widen lo..hi")
    return float(np.polyfit(t[sel], mass[sel], 1)[0])
    ### END SOLUTION


def beverloo_fit(D, W, d=1.0, g=9.81):
    """Fit Beverloo's law in 2D, W = C sqrt(g) (D - k d)^(3/2), to rates W at orifice widths D.

    D: orifice widths (m), W: discharge rates, d: grain diameter (m), g (m/s^2). Returns (C, k),
    k in grain diameters.
    """
    D = np.asarray(D, float)
    W = np.asarray(W, float)
    # HINT: with the exponent fixed, a power of the rate is linear in the orifice width
    # HINT 2: W^(2/3) is a line in D: its slope gives C, and where it crosses zero gives k, in grain diameters
    # HINT 3: y = (W / sqrt(g))^(2/3) = C^(2/3) (D - k d): np.polyfit(D, y, 1) gives slope a and intercept b; C = a^(3/2), k = -b / (a d).
    ### BEGIN SOLUTION
    y = (W / math.sqrt(g)) ** (2.0 / 3.0)
    a, b = np.polyfit(D, y, 1)
    return float(a ** 1.5), float(-b / (a * d))
    ### END SOLUTION


def strong_network(fn):
    """The strong force network: contacts whose normal force exceeds the mean.

    fn (m,): normal forces of the contacts (>= 0). Returns (share of contacts in the strong
    network, share of the total normal force they carry), two numbers in [0, 1].
    """
    fn = np.asarray(fn, float)
    # HINT: the strong network: the contacts carrying more than the average force
    # HINT 2: the share of contacts above the mean, and the share of the total force they carry
    # HINT 3: strong = fn > fn.mean().
    ### BEGIN SOLUTION
    strong = fn > fn.mean()
    return float(np.mean(strong)), float(fn[strong].sum() / fn.sum())
    ### END SOLUTION


def repose_angle(x, r, x_from, x_to, bin_width=1.0):
    """Angle of repose (degrees) of a heap flank lying between abscissae x_from and x_to.

    x (n, 2), r (n,): the grains. The free surface: in each bin of width bin_width along x, the
    highest point of any grain whose centre lies in the bin (y + r). Fit a straight line to those
    surface points (least squares) and return the angle of its slope, atan(|slope|) in degrees.
    """
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    # HINT: the slope of the free surface, not of the whole heap
    # HINT 2: bin the flank along x, take the top of each bin, fit a line
    # HINT 3: bins = np.arange(x_from, x_to, bin_width); for each, the max of y + r over grains with x in the bin; keep the non-empty bins.
    ### BEGIN SOLUTION
    edges = np.arange(x_from, x_to + 1e-12, bin_width)
    xs, ys = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        inside = (x[:, 0] >= a) & (x[:, 0] < b)
        if inside.any():
            xs.append(0.5 * (a + b))
            ys.append(float(np.max(x[inside, 1] + r[inside])))
    slope = np.polyfit(xs, ys, 1)[0]
    return float(math.degrees(math.atan(abs(slope))))
    ### END SOLUTION
