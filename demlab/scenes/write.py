"""python -m demlab.scenes.write [NAME ...]: (re)write the scene files under demlab/scenes/toml/."""
from __future__ import annotations

import sys

from . import SCENES, write_toml


def main(argv=None) -> int:
    names = list(sys.argv[1:] if argv is None else argv) or list(SCENES)
    for name in names:
        print(write_toml(name))
    return 0


if __name__ == "__main__":
    sys.exit(main())
