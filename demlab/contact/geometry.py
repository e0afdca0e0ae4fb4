"""The geometry of one contact, computed once and handed to every sub-model of the law.

    delta_n   overlap (length; < 0 while touching)
    n         unit normal from grain i towards its partner (grain j, or the wall)
    t         n rotated by +90 degrees
    vn        d(delta_n)/dt (length/time; < 0 while approaching)
    vt        tangential relative velocity of the contact points, rotation included (omega x r)
    du        tangential displacement increment of this step (length)
    dtheta    relative rotation increment of this step (radians; rolling)
    r_eff     R*: r_i r_j / (r_i + r_j), r_i against a wall
    m_eff     m*: m_i m_j / (m_i + m_j), m_i against a wall
    dt        the time step
    wall      1 against a wall (a rigid, flat partner), 0 between grains

Pairs and walls differ only in what they pass in (a wall is a partner with infinite mass and
radius, moving at the wall's velocity).
"""
import taichi as ti

from ..walls import CIRCLE, LINE

_TYPES = {}


def geometry_type(fp):
    """The Geometry struct in the engine's precision (ti.f64 or ti.f32)."""
    if fp not in _TYPES:
        vec = ti.types.vector(2, fp)
        _TYPES[fp] = ti.types.struct(delta_n=fp, n=vec, t=vec, vn=fp, vt=fp, du=fp, dtheta=fp,
                                     r_eff=fp, m_eff=fp, dt=fp, wall=ti.i32)
    return _TYPES[fp]


@ti.func
def contact_geometry(geometry: ti.template(), n, delta_n, v_rel, spin_t, dx_rel, turn_t, dtheta,
                     r_eff, m_eff, dt, wall):
    """n: unit normal (i -> partner); v_rel, dx_rel: velocity and step displacement of i minus the
    partner's; spin_t, turn_t: what rotation adds to the contact points' tangential velocity and
    displacement (omega_i r_i + omega_j r_j, and the same with the step's rotations)."""
    t = ti.Vector([-n[1], n[0]])
    return geometry(delta_n=delta_n, n=n, t=t, vn=-v_rel.dot(n), vt=v_rel.dot(t) + spin_t,
                    du=dx_rel.dot(t) + turn_t, dtheta=dtheta, r_eff=r_eff, m_eff=m_eff, dt=dt, wall=wall)


@ti.func
def wall_gap(kind, p, q, x, r):
    """delta_n of a grain (centre x, radius r) against a wall row (kind LINE: point p, inward unit
    normal q; SEGMENT: ends p, q; CIRCLE: centre p, q = (radius, +1 grains inside / -1 outside)),
    and the unit vector from the centre towards the wall: the kernels' twin of
    demlab.walls.wall_gap."""
    n = ti.Vector([0.0, 0.0])
    delta_n = 1.0
    if kind == LINE:
        delta_n = (x - p).dot(q) - r
        n = -q
    elif kind == CIRCLE:
        d = x - p
        dist = d.norm()
        out = ti.Vector([1.0, 0.0])
        if dist > 0:
            out = d / dist
        if q[1] > 0:      # a drum: the rim lies outward from the centre
            delta_n = q[0] - dist - r
            n = out
        else:             # an obstacle
            delta_n = dist - q[0] - r
            n = -out
    else:
        ab = q - p
        u = ti.min(ti.max((x - p).dot(ab) / ab.dot(ab), 0.0), 1.0)
        d = p + u * ab - x
        dist = d.norm()
        delta_n = dist - r
        if dist > 0:
            n = d / dist
    return delta_n, n
