"""WRONG ANSWER (the walls push at full speed until the pressure is first reached, and the state is taken there, grains still moving)."""
from demlab.grading import based_on

based_on(__file__, globals())


def compact_isotropic(x, r, box, pressure, kn=1.0e4, gain=0.3, speed=0.3, chunk=500, tol=0.05, max_chunks=2000):
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    scene = Scene(x=x, r=r, contact=Contact(kn=kn, restitution=0.2), walls=box_walls(box))
    with Simulation(scene) as sim:
        p = 0.0
        for _ in range(max_chunks):
            set_wall_speed(sim, speed)
            sim.step(chunk)
            p = float(np.mean(wall_pressures(sim)))
            if p >= pressure:
                return sim.state()["x"], current_box(sim)
    raise RuntimeError(f"compact_isotropic: pressure {p:.4g} (target {pressure:.4g}) not reached at rest after "
                       f"{max_chunks} chunks; fix: more chunks, or a looser tolerance")
