"""`python -m demlab COMMAND ...`: the same as the `demlab` command."""
import sys

from .cli import main

sys.exit(main())
