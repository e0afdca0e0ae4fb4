"""Ready scenes: each a Python factory make_<name>(**params) -> Scene and the same scene as a
TOML file under demlab/scenes/toml/ (demlab run demlab/scenes/toml/<name>.toml runs it).

    from demlab.scenes import make, load
    scene = make("silo", orifice=5.0)        # the factory, with parameters
    same = load("silo")                      # the scene file, with the factory's defaults
"""
