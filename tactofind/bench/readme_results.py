"""Write the results tables of README.md and docs/results.md from benchmarks/results/ (never typed).

    python benchmarks/readme_results.py [--results benchmarks/results] [--readme README.md]
                                        [--docs docs/results.md]

Replaces the lines between ``<!-- results:start -->`` and ``<!-- results:end -->``: in README
with the HEADLINE rows, in docs/results.md with every row of a table computed from the
per-scene records of the localization, interaction, retrieval, grasp and encoder tables, then
learned against scripted from the `tactofind bench rl` reports (``rl_*.json``) of real budgets
(at least 100k training steps). Each figure names its row, its scene count and the commit the
records were measured at (stamped on each record; older records: the file's). An RL report whose
agents observed the touch encoder is marked stale when it was measured before the shipped
encoder weights last changed; an Identify-v0 report measured before scenes stopped leaking the
target through candidate order is marked as such; every report says which objects its agents
were evaluated on.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
from pathlib import Path

from tactofind.bench.provenance import REPO
from tactofind.bench.records import scene_count, scored
from tactofind.bench.stats import fmt_mean_se, table_head
from tactofind.bench.world_fingerprint import row_is_stale, world_fingerprint
from tactofind_envs.atomic import atomic_write
from tactofind_envs.registration import task_name

START, END = "<!-- results:start -->", "<!-- results:end -->"
STALE_MARK = " **stale**"  # after a row's figures: measured in another world than the table's
# (label, table, rows, metrics as (record key, scale, digits, unit), paper's figure); a table is
# a results file without .json; a row given as (table, row) comes from that other table
LINES = [
    ("localization, 1 object: success / center error / displacement", "localization",
     "ours, 1 object", (("is_success", 100, 1, "%"), ("center_error", 100, 1, "cm"),
                        ("displacement", 100, 2, "cm")), "99.2 % / 3.2 cm / 1.8 cm"),
    ("localization, 3 objects", "localization", "ours, 3 objects (mu 0.5)",
     (("is_success", 100, 1, "%"), ("center_error", 100, 1, "cm"),
      ("displacement", 100, 2, "cm")), "91.3 % / 3.6 cm / 1.7 cm"),
    ("localization, particle-filter baseline, 1 / 3 objects: success", "localization",
     ("particle filter, 1 object", "particle filter, 3 objects"), (("is_success", 100, 1, "%"),),
     "94.6 % / 52.8 %"),
    ("localization, 3 objects, friction 0.25 / 0.1: success", "localization",
     ("ours, 3 objects, mu 0.25", "ours, 3 objects, mu 0.1"), (("is_success", 100, 1, "%"),),
     "82.6 % / 17.3 %"),
    ("localization, 3 objects, ideal scenario / static objects: success", "localization",
     ("ours, 3 objects, ideal", "ours, 3 objects, static"), (("is_success", 100, 1, "%"),),
     "- / -"),
    ("identification in the bin, 1 of 5 novel objects (moving / static; the paper's Tables II "
     "and III)", "interaction",
     ("ours (moving objects)", "ours (static objects)"),
     (("is_success", 100, 1, "%"),),
     "69.8 % / 86.2 %"),
    ("identification, no relocalization / noisy sensors (the paper's Table II ablations)",
     "interaction", ("no relocalization", "noisy sensors"), (("is_success", 100, 1, "%"),),
     "58.5 % / 54.4 %"),
    ("identification, friction 0.25 / 0.1", "interaction",
     ("ours, mu 0.25", "ours, mu 0.1"), (("is_success", 100, 1, "%"),), "65.3 % / 53.8 %"),
    ("identification in the paper's idealised world (scenario ideal)", "interaction",
     "ours, ideal", (("is_success", 100, 1, "%"),), "-"),
    ("full retrieval: localized and identified / target lifted and held", "retrieval", "ours",
     (("localized_and_identified", 100, 1, "%"), ("is_success", 100, 1, "%")), "76.8 % / -"),
    ("full retrieval in the paper's idealised world (scenario ideal): localized and identified / "
     "target lifted and held", "retrieval", "ours, ideal",
     (("localized_and_identified", 100, 1, "%"), ("is_success", 100, 1, "%")), "- / -"),
    ("grasping phase alone (Grasp-v1, no paper table): lifted and held, adaptive / firm squeeze",
     "grasp", ("ours (level 0)", "firm squeeze (0.36 rad)"), (("is_success", 100, 1, "%"),), "-"),
    ("same, tips of friction 1.0 / caged higher (level 3, tips 4.5 cm up)", "grasp",
     ("grippy tips (tip friction 1.0)", "high grasp (level 3)"),
     (("is_success", 100, 1, "%"),), "-"),
    ("same, in the paper's idealised world (scenario ideal)", "grasp", "ideal",
     (("is_success", 100, 1, "%"),), "-"),
    ("touch encoder, our offline protocol (each object tapped from its true center, the target "
     "alone; no paper figure shares it): one trial of 5 / 3 novel candidates", "encoder", "ours",
     (("is_success", 100, 1, "%"), ("is_success_3", 100, 1, "%")), "-"),
    ("same trials, radial-histogram baseline", "encoder", "ours",
     (("baseline_is_success", 100, 1, "%"), ("baseline_is_success_3", 100, 1, "%")), "-"),
    ("same trials, 846f8fc's encoder (trained on objects tapped in 5-object bins)", "encoder",
     "ours", (("846f8fc_is_success", 100, 1, "%"), ("846f8fc_is_success_3", 100, 1, "%")), "-"),
    ("same trials, 2c48453's encoder (trained on objects tapped alone)", "encoder",
     "ours", (("2c48453_is_success", 100, 1, "%"), ("2c48453_is_success_3", 100, 1, "%")), "-"),
    ("touch encoder, each object tapped among 2 distractors: 5 / 3 candidates", "encoder",
     "ours, each tapped among 2 distractors",
     (("is_success", 100, 1, "%"), ("is_success_3", 100, 1, "%")), "-"),
    ("same, 846f8fc's / 2c48453's encoders: 5 candidates", "encoder",
     "ours, each tapped among 2 distractors",
     (("846f8fc_is_success", 100, 1, "%"), ("2c48453_is_success", 100, 1, "%")), "-"),
    ("touch encoder in the scenarios ideal / clutter / hard (clutter and hard: each object "
     "tapped in a touching group of 4): 5 candidates", "encoder",
     ("ours, ideal", "ours, clutter (among 3 touching distractors)",
      "ours, hard (among 3 touching distractors)"), (("is_success", 100, 1, "%"),), "-"),
]


def load(results: Path, table: str) -> tuple[dict, str]:
    path = results / f"{table}.json"
    if not path.exists():
        return {}, ""
    data = json.loads(path.read_text())
    md = results / f"{table}.md"
    commit = ""
    if md.exists():
        text = md.read_text()  # the commit the records were measured at, else the one run at
        match = re.search(r"measured at (\w+)", text) or re.search(r"- commit: (\w+)", text)
        commit = match.group(1) if match else ""
    return data["records"], commit


def cell(records: dict, row: str, metrics) -> tuple[str, str]:
    """A row's figures and its scene count; a diverged scene counts as a failure
    (``tactofind.bench.records.scored``)."""
    got = scored([r for r in records.values() if r["row"] == row])
    if not got:
        return "not run", "0"
    parts = [fmt_mean_se([r[key] for r in got if r.get(key) is not None], scale, digits, unit)
             for key, scale, digits, unit in metrics]
    return " / ".join(parts), scene_count(got)


def row_commit(records: dict, row: str, file_commit: str) -> str:
    """The commit(s) a row's records carry; records from before they were stamped: the
    results file's."""
    stamped = sorted({r["commit"] for r in records.values() if r["row"] == row and "commit" in r})
    return ", ".join(stamped) if stamped else file_commit


# The rows README shows (labels of LINES); docs/results.md shows every row and the RL table.
HEADLINE_LABELS = (
    "localization, 1 object: success / center error / displacement",
    "localization, 3 objects",
    "localization, particle-filter baseline, 1 / 3 objects: success",
    "identification in the bin, 1 of 5 novel objects (moving / static; the paper's Tables II "
    "and III)",
    "full retrieval: localized and identified / target lifted and held",
    "grasping phase alone (Grasp-v1, no paper table): lifted and held, adaptive / firm squeeze",
)
HEADLINE = tuple(i for i, line in enumerate(LINES) if line[0] in HEADLINE_LABELS)
assert len(HEADLINE) == len(HEADLINE_LABELS), "a HEADLINE label is not a label of LINES"


def published_world(results: Path) -> str | None:
    """The world most of the published records were measured in (None: none carries one).
    The tables are generated for it, not for the checked-out tree, so a code commit does not
    change README; ``--check`` compares with the checked-out world."""
    from collections import Counter

    worlds = Counter()
    for table in dict.fromkeys(line[1] for line in LINES):
        records, _ = load(results, table)
        worlds.update(r["world"] for r in records.values() if "world" in r)
    return worlds.most_common(1)[0][0] if worlds else None


def world_intro(world: str | None) -> list[str]:
    """The line above a results table naming the world its rows come from."""
    if world is None:
        return ["No row carries a world fingerprint yet (`tactofind.bench.world_fingerprint`): "
                "every row below was measured in an earlier world than the one that ships and "
                "is marked **stale** until it is regenerated.", ""]
    return [f"Rows measured in world `{world}` (the fingerprint of the code, models, objects and "
            "weights that decide results, `tactofind.bench.world_fingerprint`); a row marked "
            "**stale** was measured in another world and is due for regeneration.", ""]


def table_lines(results: Path, only: tuple[int, ...] | None = None,
                links_to: str = "benchmarks/results/") -> list[str]:
    world = published_world(results)
    lines = world_intro(world) + table_head("what", "ours (scenes)", "paper (sim)", "file")
    for index, (label, table, rows, metrics, paper) in enumerate(LINES):
        if only is not None and index not in only:
            continue
        rows = (rows,) if isinstance(rows, str) else rows
        rows = [(table, row) if isinstance(row, str) else row for row in rows]
        cells, commits = [], {}  # source -> the commits of its rows, in row order
        stale = False
        for source, row in rows:
            records, commit = load(results, source)
            cells.append(cell(records, row, metrics))
            stale = stale or row_is_stale(records, row, world)
            commit = row_commit(records, row, commit)
            seen = commits.setdefault(source, [])
            if commit and commit not in seen:
                seen.append(commit)
        links = [f"[{source}.md]({links_to}{source}.md)"
                 + (f", measured at {', '.join(seen)}" if seen else "")
                 for source, seen in commits.items()]
        ours = " / ".join(text for text, _ in cells)
        counts = ", ".join(str(n) for _, n in cells)
        mark = STALE_MARK if stale else ""
        lines.append(f"| {label} | {ours} ({counts}){mark} | {paper} | {'; '.join(links)} |")
    return lines


RL_BUDGET = 100_000  # smaller runs are smoke runs of the harness, not results
# by task name: a record keeps the id it was run with (Localize-v0, Localize-v1, ...)
RL_EFFORT = {"Localize": "probes", "Identify": "taps", "Retrieve": "probes", "Grasp": "lift"}


ENCODER_WEIGHTS = "tactofind_policies/encoder/weights/encoder.pt"
# The commit after which scenes keep their drawn object order: before it, Identify-v0's
# candidate index told an agent where the target's family sat (CHANGELOG, "Fixed").
ORDER_FIX = "06ad4fb"
ORDER_LEAK_TASKS = ("Identify",)
TIME_COST_CHANGE = "6913b7a"  # time_cost's default went from 0.005 to 0.001


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=False)


def encoder_since() -> str | None:
    """The commit that shipped the current touch-encoder weights (None outside a git clone)."""
    sha = _git("log", "-1", "--format=%h", "--", ENCODER_WEIGHTS).stdout.strip()
    return sha or None


def measured_before(commit: str, ref: str) -> bool:
    """Whether ``commit`` is a strict ancestor of ``ref`` (False when git cannot tell)."""
    if _git("rev-parse", "--verify", "--quiet", f"{commit}^{{commit}}").returncode != 0:
        return False
    same = _git("rev-parse", commit).stdout == _git("rev-parse", ref).stdout
    return not same and _git("merge-base", "--is-ancestor", commit, ref).returncode == 0


def rl_lines(results: Path, links_to: str = "benchmarks/results/") -> list[str]:
    """Learned vs scripted per real-budget RL report: success and the task's effort metric."""
    since = encoder_since()
    lines = ["", *table_head("learned vs scripted", "training", "learned", "scripted", "file")]
    for path in sorted(results.glob("rl_*.json")):
        data = json.loads(path.read_text())
        cfg = data["config"]
        if cfg["steps"] < RL_BUDGET:
            continue
        effort = RL_EFFORT[task_name(cfg["task"])]
        scale, unit = (100, "cm") if effort == "lift" else (1, "")
        learned = [e for eps in data["learned"].values() for e in eps]
        cells = []
        for episodes in (learned, data["scripted"]):
            success = fmt_mean_se([e["is_success"] for e in episodes], 100, 1, "%")
            spent = fmt_mean_se([e[effort] for e in episodes if e.get(effort) is not None],
                                scale, 1, unit)
            cells.append(f"{success}, {effort} {spent} ({len(episodes)})")
        md = path.with_suffix(".md")
        match = re.search(r"- commit: (\w+)", md.read_text()) if md.exists() else None
        link = f"[{md.name}]({links_to}{md.name})" + (
            f", measured at {match.group(1)}" if match else "")
        env_kwargs = dict(cfg["env_kwargs"])
        if "time_cost" not in env_kwargs and match and \
                measured_before(match.group(1), TIME_COST_CHANGE):
            env_kwargs["time_cost"] = "0.005 (the default then)"
        training = (f"{cfg['algo']}, {cfg['steps']:,} {cfg['fidelity']} steps, "
                    f"{len(cfg['seeds'])} seed(s); {cfg['control']} control"
                    + "".join(f"; {k} {v}" for k, v in sorted(env_kwargs.items()))
                    + "".join(f"; {k} {v}" for k, v in sorted(cfg["hyperparams"].items()))
                    + ("; candidate actions" if cfg.get("actions", "env") == "candidate" else "")
                    + (f"; warm start {cfg['warm_start']} episodes" if cfg.get("warm_start")
                       else "")
                    + (f", kept at weight {cfg['keep_clone']}" if cfg.get("keep_clone") else ""))
        if cfg.get("similarity") == "encoder" and match and since and \
                measured_before(match.group(1), since):
            training += (f"; **stale**: its agents observed the touch encoder replaced at {since} "
                         "(the shipped agents are re-scored in "
                         f"[shipped_agents.md]({links_to}shipped_agents.md))")
        if (task_name(cfg["task"]) in ORDER_LEAK_TASKS and match
                and measured_before(match.group(1), ORDER_FIX)):
            training += (f"; **measured before the order fix** ({ORDER_FIX}): its agents could "
                         "read the target's family from the candidate index")
        if cfg["object_set"] is None:
            split = cfg.get("eval_object_split", cfg["env_kwargs"].get("object_split", "train"))
            training += (f"; evaluated on `{split}` objects"
                         + (" (the objects it trained on)" if split == "train" else ""))
        lines.append(f"| {cfg['task']} | {training} | {cells[0]} | {cells[1]} | {link} |")
    return lines if len(lines) > 3 else []


def write_between_markers(path: Path, body: list[str]) -> None:
    """Replace the lines between START and END in ``path`` with ``body``."""
    text = path.read_text()
    if START not in text or END not in text:
        raise SystemExit(f"{path} lacks the markers {START} ... {END}")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    atomic_write(path, head + START + "\n".join(["", *body, ""]) + END + tail)


def check(results: Path) -> int:
    """Print the published rows measured in another world than the checked-out one."""
    from tactofind.bench.world_fingerprint import stale_rows

    tables = tuple(dict.fromkeys(line[1] for line in LINES))
    world = world_fingerprint()
    stale = stale_rows(results, tables, world)
    for table, rows in stale.items():
        for row, worlds in rows.items():
            print(f"stale: {table} / {row}: measured in {', '.join(worlds)}, not {world}")
    if not stale:
        print(f"every published row was measured in the checked-out world {world}")
    return 1 if stale else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=Path("benchmarks/results"))
    parser.add_argument("--readme", type=Path, default=Path("README.md"))
    parser.add_argument("--docs", type=Path, default=Path("docs/results.md"),
                        help="the docs page that shows every row and the RL table")
    parser.add_argument("--check", action="store_true",
                        help="write nothing: list the published rows not measured in the "
                             "checked-out world and exit 1 if there are any")
    args = parser.parse_args(argv)
    if args.check:
        return check(args.results)
    write_between_markers(args.readme, table_lines(args.results, HEADLINE))
    docs = "../benchmarks/results/"  # from docs/, as its other pages link the reports
    write_between_markers(args.docs, [*table_lines(args.results, links_to=docs),
                                      *rl_lines(args.results, links_to=docs)])
    print(f"wrote the results tables of {args.readme} (headline rows) and {args.docs} (all)")
    return 0

