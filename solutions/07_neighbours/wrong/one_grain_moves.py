"""WRONG ANSWER (as if only one grain moved: n_v = skin / (v_max dt))."""
from demlab.grading import based_on

based_on(__file__, globals())


def safe_rebuild_interval(v_max, dt, skin):
    closing = v_max * dt
    n_v = math.floor(skin / closing)
    if n_v < 1:
        raise ValueError(f"skin = {skin:g} is less than 2 v_max dt = {closing:g}: even a rebuild at every step "
                         f"can miss a contact; fix: skin >= {closing:g}, or a smaller dt")
    return n_v
