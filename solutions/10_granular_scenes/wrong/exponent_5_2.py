"""WRONG ANSWER (the 3D exponent 5/2 used for a 2D silo)."""
from demlab.grading import based_on

based_on(__file__, globals())


def beverloo_fit(D, W, d=1.0, g=9.81):
    D = np.asarray(D, float)
    W = np.asarray(W, float)
    y = (W / math.sqrt(g)) ** (2.0 / 5.0)
    a, b = np.polyfit(D, y, 1)
    return float(a ** 2.5), float(-b / (a * d))
