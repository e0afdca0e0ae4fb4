"""WRONG ANSWER (Z = N_c / n: each contact counted for one grain only)."""
from demlab.grading import based_on

based_on(__file__, globals())


def coordination_number(pairs, n):
    pairs = np.asarray(pairs).reshape(-1, 2)
    return len(pairs) / n
