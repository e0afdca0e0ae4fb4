"""Checks for lesson 10. References: synthetic records built from known laws (a discharge at a
known rate with a start-up transient and an emptying tail; Beverloo's law with known C and k plus
noise), closed-form statistics of force distributions (exponential: P(f > <f>) = 1/e, and those
contacts carry 2/e of the load; uniform: 1/2 and 3/4), and heaps built at a known slope."""
import math

import numpy as np
from scipy.spatial import cKDTree

from demlab.grading import Result, Stage, close


def _finite(v, what):
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise AssertionError(f"{what}: got {v!r}, expected a number") from None
    if not math.isfinite(v):
        raise AssertionError(f"{what} is {v}: not a finite number")
    return v


def check_flow_rate(ex, rng):
    rate, total = rng.uniform(8.0, 16.0), rng.uniform(250.0, 350.0)
    # discharged mass: the flow builds up from t0 over `ramp` (the arch breaks), runs steady, and
    # the last quarter leaves slowly (time constant tau) as the silo empties
    t = np.linspace(0.0, 40.0, 801)
    t0, ramp, tau = rng.uniform(2.0, 3.0), rng.uniform(2.0, 3.0), 12.5
    s = np.clip(t - t0, 0.0, None)
    m = np.where(s < ramp, rate * s ** 2 / (2 * ramp), rate * (s - ramp / 2))
    t_end = t0 + ramp / 2 + 0.75 * total / rate          # when the steady part has let 75% out
    m = np.where(t > t_end, 0.75 * total + 0.25 * total * (1 - np.exp(-(t - t_end) / tau)), m)
    # a weighed record: a little noise, so that the fit is a fit (the range is what it must get right)
    m = m + rng.normal(0.0, 1e-3 * total, len(m)) * (m > 0)
    got = _finite(ex.flow_rate(t, m), "flow_rate")
    res = close(got, rate, rel=0.005, what="steady discharge rate",
                hint=("the mean rate over the whole record includes the start and the emptying tail: fit only "
                      "between lo and hi of the final mass" if abs(got - m[-1] / t[-1]) < 0.05 * rate else
                      "a least-squares line through the records between lo and hi of the final mass"))
    if not res.ok:
        return res
    # exactly three records in range is enough; fewer is refused
    three = ex.flow_rate([0.0, 1.0, 2.0, 3.0, 4.0], [0.0, 2.0, 3.0, 4.0, 10.0])
    if not (isinstance(three, (int, float)) and abs(three - 1.0) < 1e-9):
        return Result(False, f"flow_rate([0, 1, 2, 3, 4], [0, 2, 3, 4, 10]): three records (2, 3, 4) lie between 10% "
                             f"and 60% of the final mass, slope 1; got {three!r}")
    try:
        ex.flow_rate([0.0, 1.0, 2.0], [0.0, 0.0, 5.0])
    except ValueError:
        return Result(True, f"steady rate {got:.4g} (true {rate:.4g}); too short a record is refused")
    return Result(False, "flow_rate([0, 1, 2], [0, 0, 5]) has no record between 10% and 60% of the final mass, "
                         "yet it returned: raise ValueError")


def check_beverloo(ex, rng):
    g = 9.81
    # grain sizes other than 1 (a fit that forgets d passes at d = 1 only), noisy rates
    for C, k, d in ((rng.uniform(0.8, 1.0), rng.uniform(1.3, 1.7), rng.uniform(0.4, 0.7)),
                    (rng.uniform(0.5, 0.7), rng.uniform(2.2, 2.6), rng.uniform(1.5, 2.5))):
        D = d * np.array([3.0, 4.0, 5.0, 6.0, 8.0, 10.0])
        W = C * math.sqrt(g) * (D - k * d) ** 1.5 * (1 + rng.normal(0, 0.01, len(D)))
        out = ex.beverloo_fit(D, W, d=d, g=g)
        if not (isinstance(out, tuple) and len(out) == 2):
            raise AssertionError("beverloo_fit must return a pair (C, k)")
        c_fit, k_fit = _finite(out[0], "C"), _finite(out[1], "k")
        if abs(k_fit - k) > 0.1 or abs(c_fit / C - 1) > 0.05:
            return Result(False, f"rates from W = {C:.3g} sqrt(g) (D - {k:.3g} d)^(3/2) with d = {d:.3g} (1% noise): you "
                                 f"found C = {c_fit:.3g}, k = {k_fit:.3g}: is the exponent 3/2 (2D), so that W^(2/3) "
                                 f"is linear in D, is sqrt(g) taken out before, and is k in grain diameters "
                                 f"(the intercept divided by d)?")
    return Result(True, f"Beverloo's C and k recovered from noisy rates (last: C = {c_fit:.3f}, k = {k_fit:.2f})")


def check_strong(ex, rng):
    cases = [("exponential", rng.exponential(1.0, 200_000), math.exp(-1), 2 * math.exp(-1)),
             ("uniform on [0, 2]", rng.uniform(0.0, 2.0, 200_000), 0.5, 0.75)]
    for name, fn, share, load in cases:
        out = ex.strong_network(fn)
        if not (isinstance(out, tuple) and len(out) == 2):
            raise AssertionError("strong_network must return a pair (share of contacts, share of load)")
        a, b = _finite(out[0], "share of contacts"), _finite(out[1], "share of load")
        if abs(a - share) > 0.005:
            return Result(False, f"{name} forces: {a:.3f} of the contacts are strong, expected {share:.3f}: the "
                                 f"threshold is the mean force, not the median")
        if abs(b - load) > 0.005:
            return Result(False, f"{name} forces: the strong contacts carry {b:.3f} of the load, expected "
                                 f"{load:.3f}: the sum of their forces over the sum of all forces")
    # a force exactly at the mean is not above it
    k = rng.uniform(1.0, 10.0)
    out = ex.strong_network(np.array([0.0, k, 2 * k]))
    if not (isinstance(out, tuple) and len(out) == 2 and abs(out[0] - 1 / 3) < 1e-9 and abs(out[1] - 2 / 3) < 1e-9):
        return Result(False, f"forces (0, {k:.3g}, {2 * k:.3g}) of mean {k:.3g}: only the third exceeds the mean, so "
                             f"(1/3, 2/3) expected; got {out!r}: strong means strictly above the mean")
    return Result(True, "exponential forces: 1/e of the contacts carry 2/e of the load, as expected")


def _heap(angle_deg, seed):
    """A triangular heap of grains at a known slope: disks of a jittered triangular lattice kept
    under the line y = tan(angle) (x_apex - |x - x_apex|), a rounded cap at the top."""
    rng = np.random.default_rng(seed)
    r0 = 0.5
    k = 120
    a, b = np.meshgrid(np.arange(k), np.arange(60))
    x = np.stack([(a.ravel() + 0.5 * (b.ravel() % 2)) * 2 * r0, r0 + b.ravel() * math.sqrt(3) * r0], 1)
    x += rng.uniform(-0.05, 0.05, x.shape)
    apex = 60.0
    tan = math.tan(math.radians(angle_deg))
    top = tan * (apex - np.abs(x[:, 0] - apex))
    top = np.minimum(top, tan * apex - 3.0)           # a flattened cap
    keep = x[:, 1] + r0 <= top
    return x[keep], np.full(int(keep.sum()), r0), apex


def check_repose(ex, rng):
    for angle in (rng.uniform(20.0, 25.0), rng.uniform(30.0, 35.0)):
        x, r, apex = _heap(angle, seed=int(rng.integers(1 << 30)))
        # the left flank between 10% and 80% of the way from the foot to the apex, then the right one
        got = _finite(ex.repose_angle(x, r, 0.1 * apex, 0.8 * apex, bin_width=1.0), "repose_angle")
        if abs(got - angle) <= 1.5:
            got = _finite(ex.repose_angle(x, r, 1.2 * apex, 1.9 * apex, bin_width=1.0), "repose_angle (right flank)")
        if abs(got - angle) > 1.5:
            inside = (x[:, 0] >= 0.1 * apex) & (x[:, 0] < 0.8 * apex)
            slope_all = np.polyfit(x[inside, 0], x[inside, 1], 1)[0]
            hint = ("it looks like a fit through every grain of the flank: keep only the highest point of each bin"
                    if abs(got - math.degrees(math.atan(abs(slope_all)))) < 1.0 else
                    "atan of the slope of the line through the surface points, in degrees")
            return Result(False, f"a heap built at {angle:.2f} degrees: you measured {got:.2f} on a flank: {hint}")
    return Result(True, f"two heaps (about 22 and 33 degrees) measured to within 1.5 degrees (last: {got:.2f}, "
                        f"built at {angle:.2f})")


STAGES = [
    Stage("discharge rate", 2, check_flow_rate, time_limit=30,
          description="flow_rate: the steady slope, without the start-up and the tail"),
    Stage("Beverloo fit", 3, check_beverloo, time_limit=30,
          description="beverloo_fit: C and k with the 2D exponent 3/2"),
    Stage("strong network", 2, check_strong, time_limit=30,
          description="strong_network: contacts above the mean force and their share of the load"),
    Stage("angle of repose", 3, check_repose, time_limit=30,
          description="repose_angle: the slope of the free surface"),
]

WRONG = {
    "mean_rate.py": ["discharge rate"],
    "exponent_5_2.py": ["Beverloo fit"],
    "median_threshold.py": ["strong network"],
    "all_grains_slope.py": ["angle of repose"],
}
