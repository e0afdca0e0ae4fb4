"""`demlab report`: error against run time on cases with known answers, and the stability campaign.

Two things a DEM user must know before trusting a run:

1. How much accuracy each second of computing buys. `run_suite` runs cases whose answer is known
   in closed form (free fall, a spring, a normal impact's restitution and contact duration, an
   oblique impact, a disk rolling or sliding down an incline, the RSA packing fraction) over a
   range of dt, integrators, broad phases and f32/f64, and records the error against the reference
   and the wall time. `orders` fits the observed order of convergence of each series.

2. Where the scheme stops being stable. `CAMPAIGN` holds extreme scenes (stiff contacts, tiny
   masses, mass and size ratios, overdamped contacts, kt >= kn, a dense packing, a fast impact,
   long undamped and resting runs). `observed_limit` bisects dt until the engine stops the run
   (a fault, an overlap blow-up, the energy growing); `linear_limit` is an independent reference:
   the exact stability limit of the lecture's leapfrog for the scene linearised about its start
   (spectral radius of the scheme's amplification matrix). Both are compared with the engine's
   estimate (`demlab.stability.critical_dt`).

    demlab report [--out DIR] [--json FILE] [--quick] [--stability FILE.md]

Each case runs K identical, independent copies side by side (grains far apart), so the wall time
measures the steps and not the launch of the kernel.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .errors import FaultError, StabilityError
from .scene import Contact, Run, Scene
from .walls import Wall

G = 9.81

# ====================================================================== the stability campaign

FLOOR = Wall.line((0.0, 0.0), (0.0, 1.0))


def stack(n=2, r=0.5, density=1.0, contact=None, squeeze=1.5, v=None, omega=None, gravity=(0.0, -G)):
    """n grains stacked on a floor under gravity. Each contact starts squeezed by `squeeze` times its
    static overlap (the weight above it / k_n), so the column oscillates about its rest state."""
    contact = contact or Contact(kn=1e5)
    dens = np.broadcast_to(np.asarray(density, float), (n,)).copy()
    r = np.broadcast_to(np.asarray(r, float), (n,)).copy()
    m = dens * math.pi * r ** 2
    load = np.cumsum(m[::-1])[::-1] * math.hypot(*gravity)   # weight carried by the contact below grain k
    delta = squeeze * load / contact.kn
    y = np.zeros(n)
    y[0] = r[0] - delta[0]
    for k in range(1, n):
        y[k] = y[k - 1] + r[k - 1] + r[k] - delta[k]
    return Scene(x=np.column_stack([np.zeros(n), y]), r=r, v=v, omega=omega, density=dens, contact=contact,
                 walls=[FLOOR], run=Run(gravity=tuple(gravity), check_dt=False))


def hex_box(nx=10, ny=10, r=0.5, squeeze=0.01, contact=None):
    """A hexagonal crystal of equal disks, every contact overlapping by `squeeze` x r, held by a ring
    of fixed grains of the same lattice: uniform compression, so the crystal is at rest in
    equilibrium with six contacts per grain. Small random velocities excite every mode."""
    pitch = 2.0 * r * (1.0 - squeeze / 2.0)
    dy = pitch * math.sqrt(3.0) / 2.0
    pts, ring = [], []
    for j in range(ny + 2):
        for i in range(nx + 2):
            pts.append((pitch * i + (pitch / 2 if j % 2 else 0.0), dy * j))
            ring.append(i in (0, nx + 1) or j in (0, ny + 1))
    x = np.array(pts)
    rng = np.random.default_rng(7)
    v = rng.normal(0.0, 1e-3, x.shape)
    fixed = np.array(ring)
    v[fixed] = 0.0
    return Scene(x=x, r=np.full(len(x), r), v=v, fixed=fixed, contact=contact or Contact(kn=1e5),
                 run=Run(check_dt=False))


def size_ratio_bed(ratio=20, r_big=0.5, rows=3, width=4.0, contact=None):
    """A big grain resting on a bed of `rows` hexagonal rows of small grains (radius r_big / ratio)
    in a box, under gravity: a 1:ratio size ratio (1:ratio^2 masses), many contacts per small grain."""
    rs = r_big / ratio
    pitch = 2.0 * rs * 0.995
    dy = pitch * math.sqrt(3.0) / 2.0
    nx = int(width / pitch)
    pts = [(rs + pitch * i + (pitch / 2 if j % 2 else 0.0), rs * 0.995 + dy * j) for j in range(rows) for i in range(nx)]
    x = np.array(pts)
    top = x[:, 1].max()
    xc = x[:, 0].mean()
    x = np.vstack([x, [xc, top + rs + r_big - 0.01 * rs]])
    r = np.concatenate([np.full(len(pts), rs), [r_big]])
    right = x[:len(pts), 0].max() + rs * 0.995
    walls = [FLOOR, Wall.line((0.0, 0.0), (1.0, 0.0)), Wall.line((right, 0.0), (-1.0, 0.0))]
    return Scene(x=x, r=r, contact=contact or Contact(kn=1e5), walls=walls,
                 run=Run(gravity=(0.0, -G), check_dt=False))


def slope_rest(angle_deg=20.0, mu=0.5):
    """A disk at rest on a floor, gravity tilted by `angle_deg` (a slope below the friction
    angle), friction and normal damping: it must stay put (no creep)."""
    a = math.radians(angle_deg)
    g = (G * math.sin(a), -G * math.cos(a))
    kn = 1e5
    c = Contact(kn=kn, restitution=0.5, kt=2.0 / 7.0 * kn, mu=mu)
    return stack(1, contact=c, squeeze=1.0, gravity=g)


def impact(speed_factor=0.4, r=0.5, kn=1e5):
    """A grain flying at v = speed_factor r omega_n at a floor (no gravity): a step of 0.5 r / v
    (the engine's tunnelling guard) is shorter than the contact's limit 2 / omega_n."""
    m = math.pi * r * r
    omega = math.sqrt(kn / m)
    v = speed_factor * r * omega
    return Scene(x=[[0.0, r + 3.0 * r]], r=[r], v=[[0.0, -v]], contact=Contact(kn=kn), walls=[FLOOR],
                 run=Run(check_dt=False))


@dataclass
class CampaignCase:
    name: str
    what: str
    build: object                 # () -> Scene
    steps: int = 4000             # length of each bisection run
    long_steps: int = 0           # a long run at 0.9 x the estimate (energy drift, creep)
    slow: bool = False


def _zeta_gamma(zeta, m_eff, kn):
    return 2.0 * zeta * math.sqrt(m_eff * kn)


M_HALF = math.pi * 0.25 / 2.0      # m* of two r = 0.5 grains of density 1

CAMPAIGN = [
    CampaignCase("single", "one grain resting on a floor (reference)", lambda: stack(1)),
    CampaignCase("damped", "the same, restitution e = 0.5 (zeta = 0.215)",
                 lambda: stack(1, contact=Contact(kn=1e5, restitution=0.5))),
    CampaignCase("stack", "two grains stacked on a floor", lambda: stack(2)),
    CampaignCase("stiff", "stack, k_n raised by 1e6 (1e11)", lambda: stack(2, contact=Contact(kn=1e11))),
    CampaignCase("tiny_mass", "stack of 10 um grains (m = 3e-10)", lambda: stack(2, r=1e-5)),
    CampaignCase("mass_ratio", "light grain (1:1e4) squeezed between floor and a heavy grain",
                 lambda: stack(2, density=[1e-4, 1.0])),
    CampaignCase("mass_ratio_top", "light grain (1:1e4) resting on a heavy grain",
                 lambda: stack(2, density=[1.0, 1e-4]), steps=12000),
    CampaignCase("size_ratio", "big grain on a bed of grains 20x smaller (3 rows)", size_ratio_bed, steps=2000),
    CampaignCase("overdamped", "stack, zeta = 2 (gamma_n constant)",
                 lambda: stack(2, contact=Contact(kn=1e5, gamma_n=_zeta_gamma(2.0, M_HALF, 1e5)))),
    CampaignCase("kt_ge_kn", "stack with friction, k_t = k_n, mu = 5 (no slip): rotation fastest",
                 lambda: stack(2, contact=Contact(kn=1e5, kt=1e5, mu=5.0), v=[[0.0, 0.0], [1e-3, 0.0]])),
    CampaignCase("dense", "compressed hexagonal crystal held by fixed grains, 6 contacts per grain", hex_box, steps=3000),
    CampaignCase("impact", "grain hitting a floor at v = 0.4 r omega_n (tunnelling guard)", impact, steps=300),
    CampaignCase("undamped_long", "stack, no damping, 10^6 steps", lambda: stack(2), long_steps=1_000_000, slow=True),
    CampaignCase("resting_long", "grain on a 20 deg slope, mu = 0.5, e = 0.5, 10^6 steps", slope_rest,
                 long_steps=1_000_000, slow=True),
]

# the engine's energy check counts the dashpot's dissipation as gamma v_est^2 dt, first order in dt:
# near the limit it reads a few per cent of growth on a stable damped run; an unstable run grows by
# 100 % within a few hundred steps, so the campaign stops a run at 25 %
CAMPAIGN_ENERGY_TOLERANCE = 0.25


def blow_up(scene, dt, steps, checks=10, energy_tolerance=CAMPAIGN_ENERGY_TOLERANCE):
    """Run `steps` at dt (check_dt off); None if it survived, else why it was stopped: the engine's
    guards (overlap, non-finite, tunnelling, its energy check) or the total energy growing by more
    than energy_tolerance x the energy in play. The second test is the engine's own with no
    absolute floor: the engine ignores growth below 1e-12, which hides every blow-up of grains
    lighter than about 1e-8 (their energies are far below it)."""
    from .simulation import Simulation
    try:
        with Simulation(scene, dt=dt, energy_tolerance=energy_tolerance) as sim:
            e0 = sim.energies()
            chunk = max(steps // checks, 1)
            while sim.steps_done < steps:
                sim.run(steps=min(chunk, steps - sim.steps_done), check_every=chunk)
                en = sim.energies()
                scale = abs(en["kinetic"]) + abs(en["elastic"]) + abs(en["dissipated"]) + abs(en["wall_work"]) + \
                    abs(en["potential"] - e0["potential"])
                growth = en["total"] - e0["total"]
                if not math.isfinite(growth) or growth > energy_tolerance * scale:
                    return (f"StabilityError: the total energy grew by {growth:.3g} ({growth / scale:.1%} of the "
                            f"energy in play) by step {sim.steps_done}")
        return None
    except (StabilityError, FaultError) as exc:
        return f"{type(exc).__name__}: {exc}"


def observed_limit(scene, steps, start, rel=0.01, grow=1.25, cap=16.0):
    """The smallest dt (to a relative precision rel) at which the run blows up, bisected from
    `start` (which must survive). Returns (dt, reason); (inf, '') if it survives cap x start."""
    lo = start
    why = blow_up(scene, lo, steps)
    if why:
        raise StabilityError(f"observed_limit: the run already blows up at the starting dt {start:.4g}: {why}")
    hi = lo * grow
    while True:
        why = blow_up(scene, hi, steps)
        if why:
            break
        lo, hi = hi, hi * grow
        if hi > cap * start:
            return math.inf, ""
    while hi / lo > 1.0 + rel:
        mid = math.sqrt(lo * hi)
        w = blow_up(scene, mid, steps)
        if w:
            hi, why = mid, w
        else:
            lo = mid
    return hi, why


# ---------------------------------------------------------------------- linearised reference
def _jacobians(scene):
    """Rows (J, k, gamma) of every contact present at the start: J maps the generalised velocities
    (x, y, theta per grain) to the contact's normal or tangential relative motion."""
    from .broadphase import pairs_brute_numpy
    from .contact import damping as dmp
    from .stability import damping_of, wall_gaps
    c = scene.contact
    n = scene.n
    (dn_mode, dn_coef), (dt_mode, dt_coef) = damping_of(c)
    m = scene.m
    inv = np.where(scene.fixed, 0.0, 1.0 / m)
    rows = []

    def add(jn, jt, m_eff):
        rows.append((jn, c.kn, dmp.gamma_host(dn_mode, dn_coef, m_eff, c.kn)))
        if c.friction:
            rows.append((jt, c.kt, dmp.gamma_host(dt_mode, dt_coef, m_eff, c.kt)))

    pairs = pairs_brute_numpy(scene.x, scene.r, 0.0)
    for i, j in pairs:
        if scene.fixed[i] and scene.fixed[j]:
            continue
        d = scene.x[j] - scene.x[i]
        nrm = d / np.linalg.norm(d)
        t = np.array([-nrm[1], nrm[0]])
        jn, jt = np.zeros(3 * n), np.zeros(3 * n)
        jn[3 * i:3 * i + 2], jn[3 * j:3 * j + 2] = -nrm, nrm
        jt[3 * i:3 * i + 2], jt[3 * j:3 * j + 2] = t, -t
        jt[3 * i + 2], jt[3 * j + 2] = scene.r[i], scene.r[j]
        add(jn, jt, 1.0 / (inv[i] + inv[j]))
    if scene.walls:
        gaps = wall_gaps(scene.x, scene.r, scene.walls)
        for i, w in zip(*np.nonzero(gaps < 0)):
            wall = scene.walls[w]
            if wall.kind == "line":
                nrm = -wall.normal
            else:
                ab = wall.b - wall.a
                u = np.clip((scene.x[i] - wall.a) @ ab / (ab @ ab), 0.0, 1.0)
                d = wall.a + u * ab - scene.x[i]
                nrm = d / np.linalg.norm(d)
            t = np.array([-nrm[1], nrm[0]])
            jn, jt = np.zeros(3 * n), np.zeros(3 * n)
            jn[3 * i:3 * i + 2] = -nrm
            jt[3 * i:3 * i + 2], jt[3 * i + 2] = t, scene.r[i]
            add(jn, jt, m[i])
    return rows


def linear_limit(scene, tunnel_fraction=0.5):
    """The exact stability limit of the lecture's leapfrog for the scene linearised about its start
    (contacts present then, their springs and dashpots; geometric stiffness neglected), and the
    tunnelling guard tunnel_fraction r / |v|. Independent of demlab.stability.

    Undamped: dt = 2 / omega_max with omega_max^2 the largest eigenvalue of M^-1 K. Damped: the
    smallest dt where the spectral radius of the one-step map of (q, v_{k-1/2}, a_{k-1}) exceeds 1:
        q' = q + dt v;  a' = -M^-1 (K q' + C (v + a dt / 2));  v' = v + dt a'."""
    n = scene.n
    rows = _jacobians(scene)
    free = np.repeat(~scene.fixed, 3)
    mass = np.column_stack([scene.m, scene.m, scene.inertia]).ravel()
    speed = np.linalg.norm(scene.v, axis=1) / scene.r
    travel = tunnel_fraction / speed.max() if speed.max() > 0 else math.inf
    if not rows:
        return travel
    J = np.array([r[0] for r in rows])
    K = J.T @ (np.array([r[1] for r in rows])[:, None] * J)
    C = J.T @ (np.array([r[2] for r in rows])[:, None] * J)
    keep = free & ((np.abs(K).sum(1) > 0) | (np.abs(C).sum(1) > 0))
    K, C, mass = K[np.ix_(keep, keep)], C[np.ix_(keep, keep)], mass[keep]
    s = 1.0 / np.sqrt(mass)
    Ks = s[:, None] * K * s[None, :]       # M^-1/2 K M^-1/2: symmetric, same spectrum as M^-1 K
    Cs = s[:, None] * C * s[None, :]
    omega = math.sqrt(max(float(np.linalg.eigvalsh(Ks).max()), 0.0))
    undamped = 2.0 / omega if omega > 0 else math.inf
    if not np.any(Cs):
        return min(undamped, travel)
    d = len(mass)
    eye = np.eye(d)

    def radius(h):
        A = np.zeros((3 * d, 3 * d))
        # a' = -Ks (q + h v) - Cs (v + h a / 2), in the scaled coordinates M^1/2 q
        A[2 * d:, :d] = -Ks
        A[2 * d:, d:2 * d] = -h * Ks - Cs
        A[2 * d:, 2 * d:] = -0.5 * h * Cs
        A[:d, :d], A[:d, d:2 * d] = eye, h * eye
        A[d:2 * d] = h * A[2 * d:]
        A[d:2 * d, d:2 * d] += eye
        return float(np.abs(np.linalg.eigvals(A)).max())

    # the first h where the radius exceeds 1: scan up to the undamped limit, then bisect
    hs = undamped * np.linspace(0.02, 1.0, 50)
    bad = next((k for k, h in enumerate(hs) if radius(h) > 1.0 + 1e-9), None)
    if bad is None:
        return min(undamped, travel)
    lo, hi = (hs[bad - 1] if bad else 0.0), hs[bad]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if radius(mid) > 1.0 + 1e-9:
            hi = mid
        else:
            lo = mid
    return min(hi, travel)


@dataclass
class CampaignResult:
    name: str
    what: str
    n: int
    estimate: float
    mode: str
    linear: float
    observed: float
    reason: str
    stable_at_0_9: bool
    long: dict = field(default_factory=dict)
    wall_s: float = 0.0

    @property
    def ratio(self):
        return self.observed / self.estimate

    def row(self):
        obs = "> 16 x" if math.isinf(self.observed) else f"{self.observed:.4g}"
        return dict(case=self.name, n=self.n, estimate=self.estimate, mode=self.mode, linear=self.linear,
                    observed=obs, ratio=self.ratio, stable_at_0_9=self.stable_at_0_9, stopped_by=_short(self.reason),
                    **self.long)


def _short(reason):
    if not reason:
        return ""
    if "energy grew" in reason:
        return "energy growth"
    if "overlap" in reason:
        return "overlap blow-up"
    if "moved" in reason:
        return "tunnelling guard"
    if "non-finite" in reason:
        return "non-finite"
    return reason.split(":")[0]


def run_case(case: CampaignCase, long: bool = True, rel: float = 0.01) -> CampaignResult:
    """Estimate, linearised limit, observed threshold, and the run at 0.9 x the estimate."""
    from .simulation import Simulation
    t0 = time.perf_counter()
    scene = case.build()
    with Simulation(scene) as sim:          # the engine's estimate (its default dt_factor 0.1)
        est = sim.estimate
    lin = linear_limit(scene)
    why = blow_up(scene, 0.9 * est.dt, case.steps)
    stable = why is None
    obs, reason = observed_limit(scene, case.steps, 0.9 * est.dt, rel=rel) if stable else (0.9 * est.dt, why)
    extra = {}
    if long and case.long_steps:
        extra = long_run(scene, 0.9 * est.dt, case.long_steps)
    return CampaignResult(case.name, case.what, scene.n, est.dt, est.mode, lin, obs, reason, stable, extra,
                          time.perf_counter() - t0)


def long_run(scene, dt, steps, chunks=20):
    """A long run at dt: the largest drift of the total energy (relative to the energy in play at
    the start) and of the positions (relative to the smallest radius), sampled `chunks` times."""
    from .simulation import Simulation
    with Simulation(scene, dt=dt, energy_tolerance=CAMPAIGN_ENERGY_TOLERANCE) as sim:
        e0 = sim.energies()
        scale = e0["kinetic"] + e0["elastic"] + 1e-300
        x0 = sim.state()["x"]
        # after the first chunk the grains have settled (damped) or are oscillating (undamped)
        sim.run(steps=steps // chunks, check_every=steps // chunks)
        x1 = sim.state()["x"]
        de = dx = 0.0
        for _ in range(chunks - 1):
            sim.run(steps=steps // chunks, check_every=steps // chunks)
            en = sim.energies()
            de = max(de, abs(en["total"] - e0["total"]) / scale)
            dx = max(dx, float(np.abs(sim.state()["x"] - x1).max()) / float(scene.r.min()))
        wall = sim.wall_s
        steps_done = sim.steps_done
    return dict(long_steps=steps_done, energy_drift=de, position_drift=dx, long_wall_s=wall,
                first_move=float(np.abs(x1 - x0).max()) / float(scene.r.min()))


def campaign_markdown(results) -> str:
    lines = ["| case | grains | estimate dt | mode | linearised limit | observed limit | observed / estimate | "
             "0.9 x estimate | stopped by |",
             "|---|---|---|---|---|---|---|---|---|"]
    for res in results:
        obs = "> 16 x est." if math.isinf(res.observed) else f"{res.observed:.4g}"
        lines.append(f"| {res.name} | {res.n} | {res.estimate:.4g} | {res.mode} | {res.linear:.4g} | {obs} | "
                     f"{res.ratio:.2f} | {'stable' if res.stable_at_0_9 else 'BLOWS UP'} | {_short(res.reason)} |")
    longs = [res for res in results if res.long]
    if longs:
        lines += ["", "| long run | steps | wall s | energy drift / energy in play | position drift / r |",
                  "|---|---|---|---|---|"]
        for res in longs:
            d = res.long
            lines.append(f"| {res.name} | {d['long_steps']:,} | {d['long_wall_s']:.2f} | {d['energy_drift']:.2e} | "
                         f"{d['position_drift']:.2e} |")
    return "\n".join(lines)
