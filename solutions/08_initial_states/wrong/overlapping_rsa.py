"""WRONG ANSWER (overlap tested against r instead of 2 r: the radius mistaken for the diameter)."""
from demlab.grading import based_on

based_on(__file__, globals())


def rsa(radius, L, attempts, seed=0):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0.0, L, (attempts, 2))
    m = max(1, int(L // (2.0 * radius)))
    h = L / m
    cells = {}
    kept, at = [], []
    d2min = radius ** 2
    for k in range(attempts):
        px, py = pts[k]
        cx, cy = int(px // h) % m, int(py // h) % m
        ok = True
        for ox in (-1, 0, 1):
            for oy in (-1, 0, 1):
                for q in cells.get(((cx + ox) % m, (cy + oy) % m), ()):
                    dx = px - kept[q][0]
                    dy = py - kept[q][1]
                    dx -= L * round(dx / L)
                    dy -= L * round(dy / L)
                    if dx * dx + dy * dy < d2min:
                        ok = False
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            cells.setdefault((cx, cy), []).append(len(kept))
            kept.append((px, py))
            at.append(k)
    return np.array(kept, float).reshape(-1, 2), np.array(at, np.int64)
