"""WRONG ANSWER (the rest test runs before the first chunk, when every grain is still at rest)."""
from demlab.grading import based_on

based_on(__file__, globals())


def settle(x, r, width, gravity=10.0, kn=1.0e4, chunk=500, max_chunks=200):
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    walls = [Wall.line((0.0, 0.0), (0.0, 1.0)), Wall.line((0.0, 0.0), (1.0, 0.0)),
             Wall.line((width, 0.0), (-1.0, 0.0))]
    scene = Scene(x=x, r=r, contact=Contact(kn=kn, restitution=0.2), walls=walls,
                  run=Run(gravity=(0.0, -gravity)))
    with Simulation(scene) as sim:
        pe0 = sim.energies()["potential"]
        for _ in range(max_chunks):
            e = sim.energies()
            if e["kinetic"] <= 1e-7 * abs(pe0 - e["potential"]):
                s = sim.state()
                return s["x"], s["v"]
    raise RuntimeError(f"settle: the grains are not at rest after {max_chunks} chunks of {chunk} steps; fix: more "
                       f"chunks")
