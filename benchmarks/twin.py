"""The kinematic twin's agreement with physics (``tactofind.bench.twin``), a table of the bench
layer: this script is ``tactofind bench tables --only twin`` with the flags it is given.

    python benchmarks/twin.py --scenes 200 --workers 2 --budget-minutes 24 [--rows paper ideal]

Scenes are kept in ``benchmarks/results/twin.json`` (and its journal) as they finish, and a
rerun resumes from them, so 200 scenes can be gathered over several sessions. It publishes
(``--publish``) unless given ``--out DIR``.
"""

from __future__ import annotations

import sys

from tactofind.cli import main

if __name__ == "__main__":
    publish = [] if "--out" in sys.argv else ["--publish"]
    sys.exit(main(["bench", "tables", "--only", "twin", *publish, *sys.argv[1:]]))
