"""Re-score the shipped learned agents at the checked-out commit: do their published figures hold?

The benchmark lives in ``tactofind.bench.shipped``; this script runs its ``main``.
"""

from __future__ import annotations

import sys

from tactofind.bench.shipped import main

if __name__ == "__main__":
    sys.exit(main())
