"""WRONG ANSWER (rattlers removed in a single pass: the neighbours they leave short of contacts are kept)."""
from demlab.grading import based_on

based_on(__file__, globals())


def load_bearing(pairs, n, wall_contacts=None, min_contacts=3):
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    extra = np.zeros(n, int) if wall_contacts is None else np.asarray(wall_contacts, int)
    count = np.bincount(pairs.ravel(), minlength=n) + extra
    return count >= min_contacts
