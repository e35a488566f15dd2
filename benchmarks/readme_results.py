"""Write the results tables of README.md and docs/results.md from benchmarks/results/ (never typed)

The benchmark lives in ``tactofind.bench.readme_results``; this script runs its ``main``.
"""

from __future__ import annotations

import sys

from tactofind.bench.readme_results import main

if __name__ == "__main__":
    sys.exit(main())
