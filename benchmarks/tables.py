"""The paper's tables (localization, interaction, encoder, retrieval): `tactofind bench tables`.

A thin wrapper kept for the habit of running benchmarks/ scripts; the table code lives in
``tactofind.bench``. Every flag is passed through, e.g.

    python benchmarks/tables.py --only localization --scenes 200 --backend ray --address auto

It publishes (``--publish``: into benchmarks/results, seeds from 1,000,000) unless given
``--out DIR``.
"""

from __future__ import annotations

import sys

from tactofind.cli import main

if __name__ == "__main__":
    publish = [] if "--out" in sys.argv else ["--publish"]
    raise SystemExit(main(["bench", "tables", *publish, *sys.argv[1:]]))
