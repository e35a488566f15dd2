"""MuJoCo integrators, in one run: what ``integrator="implicit"`` costs and what it fixes.

The benchmark lives in ``tactofind.bench.integrators``; this script runs its ``main``.
"""

from __future__ import annotations

from tactofind.bench.integrators import main

if __name__ == "__main__":
    main()
