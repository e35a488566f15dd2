"""Why three of the paper's ablations come out the other way here: measured, not guessed.

The analysis lives in ``tactofind.bench.ablation_causes``; this script runs its ``main``.
"""

from __future__ import annotations

import sys

from tactofind.bench.ablation_causes import main

if __name__ == "__main__":
    sys.exit(main())
