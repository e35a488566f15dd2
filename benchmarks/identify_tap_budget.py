"""How much of the scripted identification's accuracy survives fewer taps (a learned agent's goal)

The benchmark lives in ``tactofind.bench.tap_budget``; this script runs its ``main``.
"""

from __future__ import annotations

import sys

from tactofind.bench.tap_budget import main

if __name__ == "__main__":
    sys.exit(main())
