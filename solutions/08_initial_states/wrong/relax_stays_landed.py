"""WRONG ANSWER (the relaxed deposit forgets to relax: each grain stays where it first lands)."""
from demlab.grading import based_on

based_on(__file__, globals())


def relaxed_deposit(radii, width, k_n, seed=0):
    rng = np.random.default_rng(seed)
    radii = np.asarray(radii, float)
    x = np.zeros((len(radii), 2))
    for k, r in enumerate(radii):
        xc = rng.uniform(r, width - r)
        x[k] = xc, drop_height(xc, r, x[:k], radii[:k])
    return x
