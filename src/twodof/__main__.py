"""``python -m twodof``: the command line, signals held from the first line."""

import sys

from twodof._start import main

sys.exit(main())
