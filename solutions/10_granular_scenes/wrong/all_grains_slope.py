"""WRONG ANSWER (the line fitted through every grain of the flank, not the surface)."""
from demlab.grading import based_on

based_on(__file__, globals())


def repose_angle(x, r, x_from, x_to, bin_width=1.0):
    x = np.asarray(x, float)
    inside = (x[:, 0] >= x_from) & (x[:, 0] < x_to)
    slope = np.polyfit(x[inside, 0], x[inside, 1], 1)[0]
    return float(math.degrees(math.atan(abs(slope))))
