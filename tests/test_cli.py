"""The `tactofind` command line: quick to ask (its help and version import no heavy library),
one name per concept across subcommands, and help text on every flag."""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from importlib.metadata import version

import pytest

from tactofind.cli import COMMANDS, build_parser, main

HEAVY = ("torch", "stable_baselines3", "sb3_contrib", "mujoco", "sklearn")
LOADED = f"\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"


def _heavy_after(code: str) -> str:
    """The heavy modules a fresh interpreter has imported after running ``code``."""
    out = subprocess.run([sys.executable, "-c", "import sys\n" + code + LOADED],
                         capture_output=True, text=True, check=True)
    return out.stdout.splitlines()[-1].strip() if out.stdout.strip() else ""


def test_building_the_parser_imports_no_heavy_library():
    assert _heavy_after("from tactofind.cli import build_parser\nbuild_parser()") == ""


@pytest.mark.parametrize("flag", ["--help", "--version"])
def test_help_and_version_import_no_heavy_library(flag):
    code = ("from tactofind.cli import main\n"
            f"try:\n    main([{flag!r}])\nexcept SystemExit:\n    pass")
    assert _heavy_after(code) == ""


def _commands(parser, prefix=()):
    """The path of every (nested) command of ``parser``, each command's module imported."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                sub.format_usage()
                yield (*prefix, name)
                yield from _commands(sub, (*prefix, name))


def _help_of_each(paths) -> str:
    """Code that asks for the --help of each command path in one interpreter."""
    return ("from tactofind.cli import main\n"
            f"for path in {paths!r}:\n"
            "    try:\n        main([*path, '--help'])\n    except SystemExit:\n        pass")


def test_every_subcommands_help_imports_no_heavy_library():
    """The help of each command builds its flags from light config modules (rl.config,
    encoder.config): no torch, SB3 or scikit-learn, and MuJoCo only for `objects` (whose
    module reads the object catalog)."""
    paths = list(_commands(build_parser()))
    light = [p for p in paths if p[0] != "objects"]
    assert ("bench", "rl") in light and ("encoder", "train") in light
    assert _heavy_after(_help_of_each(light)) == ""
    objects = [p for p in paths if p[0] == "objects"]
    assert _heavy_after(_help_of_each(objects)) in ("", "mujoco")


def test_light_config_names_agree_with_what_they_name():
    """encoder.config names the architectures and losses that models and losses define;
    rl.config the matchers and actions that rl.features and rl.candidate_tapping take."""
    from tactofind_policies.encoder import config, losses, models
    from tactofind_policies.rl import candidate_tapping, features, harness
    from tactofind_policies.rl.config import ACTIONS, MATCHERS, RLConfig

    assert config.ARCH_NAMES == tuple(models.ARCHS) and config.LOSS_NAMES == tuple(losses.LOSSES)
    assert (features.MATCHERS, candidate_tapping.ACTIONS) == (MATCHERS, ACTIONS)
    assert harness.RLConfig is RLConfig


def test_version_is_the_package_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"tactofind {version('tactofind')}"


def test_every_command_is_listed_and_loads_its_flags_when_used():
    parser = build_parser()
    assert all(name in parser.format_help() for name in COMMANDS)
    args = parser.parse_args(["bench", "replay", "--per-row", "3"])
    assert (args.command, args.per_row, callable(args.func)) == ("bench", 3, True)


def _actions(parser: argparse.ArgumentParser, prefix=()):
    """(command path, action) of every optional flag of every (nested) command."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _actions(sub, (*prefix, name))
        elif action.option_strings:
            yield prefix, action


def _loaded(parser):
    """Every flag of every (nested) command, each command's module imported."""
    for sub in parser._actions[-1].choices.values():
        sub.format_usage()
    return list(_actions(parser))


OWN = list(_loaded(build_parser()))  # `objects` (tactofind_envs.objects.builder.cli) too


@pytest.mark.parametrize("path, action", OWN, ids=[f"{' '.join(p)} {a.option_strings[0]}"
                                                   for p, a in OWN])
def test_every_flag_has_help(path, action):
    """Help that says something: more than a generated "(default: ...)" or "without"."""
    if action.help == argparse.SUPPRESS:  # a hidden, deprecated alias of a shown flag
        return
    words = re.sub(r"\(default: [^)]*\)|^without", "", action.help or "").strip()
    assert words, f"tactofind {' '.join(path)} {action.option_strings[0]} has no help"


def test_one_name_per_concept():
    """--workers (never --jobs) for worker processes, --num-objects (never --objects) for the
    objects in a bin; the old names are hidden, deprecated aliases."""
    shown = {flag for _, action in OWN if action.help != argparse.SUPPRESS
             for flag in action.option_strings}
    assert {"--workers", "--num-objects"} <= shown and not {"--jobs", "--objects"} & shown
    # and --object-split (never --split), --log-dir (never --logdir), --budget-minutes
    assert {"--object-split", "--log-dir", "--budget-minutes"} <= shown
    assert not {"--split", "--logdir", "--minutes"} & shown
    parser = build_parser()
    assert parser.parse_args(["retrieve", "--objects", "2"]).num_objects == 2
    assert parser.parse_args(["retrieve"]).num_objects == 3
    assert parser.parse_args(["encoder", "data", "--out", "d", "--jobs", "3"]).workers == 3
    assert parser.parse_args(["encoder", "data", "--out", "d"]).workers == 2
    assert parser.parse_args(["objects", "build", "--jobs", "3"]).jobs == 3
    assert parser.parse_args(["objects", "build", "--workers", "4"]).jobs == 4
    assert parser.parse_args(["objects", "build"]).jobs == 2
    for argv, key, value in [(["retrieve", "--split", "test"], "object_split", "test"),
                             (["encoder", "data", "--out", "d", "--split", "val"],
                              "object_split", "val"),
                             (["encoder", "eval", "--split", "test"], "object_split", "test"),
                             (["encoder", "train", "--data", "d", "--minutes", "2"],
                              "budget_minutes", 2.0),
                             (["encoder", "train", "--data", "d", "--logdir", "l"], "log_dir", "l"),
                             (["objects", "show", "--split", "val"], "split", "val")]:
        assert getattr(parser.parse_args(argv), key) == value, argv


@pytest.mark.parametrize("command, configs", [
    (["retrieve"], ("tactofind_policies.retrieve_cli:RetrieveConfig",)),
    (["encoder", "data"], ("tactofind_policies.encoder.config:DataConfig",)),
    (["encoder", "train"], ("tactofind_policies.encoder.config:TrainFiles",
                            "tactofind_policies.encoder.config:TrainConfig")),
    (["encoder", "eval"], ("tactofind_policies.encoder.config:EvalConfig",)),
    (["bench", "rl"], ("tactofind_policies.rl.config:RLConfig",)),
    (["record"], ("tactofind.record:RecordConfig",))])
def test_flags_are_generated_from_the_commands_configs(command, configs):
    """Each field of the command's configs is a flag of it, with the field's help, and the
    defaults parse back to the configs' defaults."""
    import dataclasses
    import importlib

    from tactofind_policies.options import config_flags, config_kwargs

    flags = {a.option_strings[0]: a for p, a in OWN if list(p) == command}
    required = {"encoder data": ["--out", "d"], "encoder train": ["--data", "d"]}
    args = build_parser().parse_args([*command, *required.get(" ".join(command), [])])
    for path in configs:
        module, name = path.split(":")
        cls = getattr(importlib.import_module(module), name)
        for flag in config_flags(cls):
            assert flag.flag in flags, f"{' '.join(command)}: no {flag.flag} for {flag.field}"
            assert cls.__dataclass_fields__[flag.field].metadata["help"] in flags[flag.flag].help
        parsed = config_kwargs(cls, args)
        for f in dataclasses.fields(cls):
            required = dataclasses.MISSING is f.default and dataclasses.MISSING is f.default_factory
            if "cli_default" in f.metadata or required:
                continue  # a command-line default of its own, or a required flag
            default = f.default_factory() if f.default is dataclasses.MISSING else f.default
            assert parsed[f.name] == default, f"{' '.join(command)}: {f.name}"


@pytest.mark.parametrize("pair, message", [
    ("num_objects", "--env-kwarg wants KEY=VALUE, got 'num_objects'"),
    ("=3", "--env-kwarg wants KEY=VALUE, got '=3'")])
def test_record_refuses_a_keyword_without_its_value_before_recording(pair, message, tmp_path,
                                                                     monkeypatch):
    monkeypatch.delenv("MINARI_DATASETS_PATH", raising=False)
    with pytest.raises(SystemExit, match=re.escape(message)):
        main(["record", "--env-kwarg", pair, "--out", str(tmp_path)])
    assert not any(tmp_path.iterdir())  # nothing half-written
    assert "MINARI_DATASETS_PATH" not in os.environ  # nor the datasets root changed


def test_record_reads_each_keyword_value_as_json_where_it_parses():
    from tactofind.record import env_keywords

    assert env_keywords(["num_objects=1", "fidelity=kinematic", "friction=[0.5, 0.1]",
                         "fast_forward=false"]) == {
        "num_objects": 1, "fidelity": "kinematic", "friction": [0.5, 0.1],
        "fast_forward": False}
    assert env_keywords(None) == {}


def test_outputs_go_to_out_and_only_publish_writes_the_published_folder(monkeypatch):
    from tactofind.bench import world_fingerprint
    from tactofind.bench.cli import DEFAULT_OUT, output_folder
    from tactofind.bench.provenance import RESULTS

    monkeypatch.setattr(world_fingerprint, "world_fingerprint", lambda: "0123456789ab")
    assert output_folder(None, False, 0) == DEFAULT_OUT == "bench_results"
    assert output_folder("mine", False, 0) == "mine"
    assert output_folder(None, True, 1_000_000) == str(RESULTS)
    with pytest.raises(ValueError, match="leave out --out"):
        output_folder("mine", True, 1_000_000)
    with pytest.raises(ValueError, match="seeds from 1,000,000, not 999,999"):
        output_folder(None, True, 999_999)
    for world in ("0123456789ab+dirty", "unknown"):  # not a world anyone can check out
        monkeypatch.setattr(world_fingerprint, "world_fingerprint", lambda w=world: w)
        with pytest.raises(ValueError, match=f"--publish: the world is {re.escape(world)}"):
            output_folder(None, True, 1_000_000)


@pytest.mark.parametrize("argv", [["bench", "tables", "--publish", "--seed-start", "5"],
                                  ["bench", "rl", "--publish", "--eval-seed-start", "5"],
                                  ["bench", "rl", "--publish", "--out", "x"]])
def test_publish_refuses_development_seeds_and_an_out_folder(argv, capsys):
    assert main(argv) == 2
    assert "--publish" in capsys.readouterr().err
