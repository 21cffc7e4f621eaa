"""The options every command shares: the algorithms offered are the registry's, and one that
needs a filter file refuses to run without one, in every command that runs an algorithm."""

import argparse

import pytest

from pipeline.cli import options
from pipeline.cli.main import build_parser, main
from pipeline.cli.options import tuned_filters
from pipeline.cueing.washouts import registry
from pipeline.errors import CueInputError


def _choices(command: str) -> tuple:
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    return next(a.choices for a in sub._actions if a.dest == "algo")


@pytest.mark.parametrize("command", ["cue", "run", "live", "motion", "omct"])
def test_every_command_offers_the_registrys_algorithms_and_the_mpc(command, monkeypatch):
    assert tuple(_choices(command)) == (*registry.REGISTRY, "mpc")
    monkeypatch.setattr(options, "ALGORITHMS", (*options.ALGORITHMS, "test-only"))
    monkeypatch.setattr(options, "SUMMARIES", {**options.SUMMARIES, "test-only": "for this test"})
    assert _choices(command)[-1] == "test-only"


@pytest.mark.parametrize("argv", [
    ["cue", "x.db", "--algo", "ga"],
    ["run", "lrop-08r-circuit", "--algo", "ga"],
    ["motion", "--algo", "ga"],
    ["live", "--algo", "ga"],
    ["omct", "--algo", "ga"],
])
def test_an_algorithm_that_needs_a_filter_file_refuses_to_run_without_one(argv, capsys, tmp_path,
                                                                        monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["robocue: error: --algo ga needs --filter FILTER.toml (written by robocue tune)"]


def test_without_a_filter_an_algorithm_that_needs_none_runs_as_it_is():
    args = argparse.Namespace(algo="optimal", filter=None)
    assert tuned_filters(args) is None
    with pytest.raises(CueInputError):
        tuned_filters(argparse.Namespace(algo="ga", filter=None))


@pytest.mark.parametrize("command", [["run", "lrop-08r-circuit"], ["live"]])
def test_a_bad_link_file_is_one_line_before_anything_starts(command, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bad = tmp_path / "link.toml"
    bad.write_text("[link]\nprefix = 3\n")
    assert main([*command, "--link", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("robocue: error: ") and "link.toml" in err[0]


def _subparsers() -> dict:
    return build_parser()._subparsers._group_actions[0].choices


def _flags(parser) -> dict[str, str]:
    """Visible option flag -> its metavar, every nested subcommand's too."""
    flags = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                flags.update(_flags(child))
        elif action.help != argparse.SUPPRESS:
            for flag in action.option_strings:
                flags[flag] = action.metavar
    return flags


FILE_FLAGS = {"--cueing": "cueing", "--tuning": "tuning", "--link": "link", "--cell": "cell",
              "--filter": "filter"}

USES = {  # the files each command reads: it takes each under the one flag name
    "cue": {"--cueing", "--filter", "--cell"}, "run": {"--cueing", "--filter", "--cell", "--link"},
    "live": {"--cueing", "--filter", "--cell", "--link"},
    "motion": {"--cueing", "--filter", "--cell", "--link"},
    "tune": {"--cueing", "--tuning", "--filter"}, "bridge": {"--cell", "--link"},
    "mock-robot": {"--cell", "--link"}, "publish-joints": {"--cell", "--link"},
    "fly": {"--link"}, "workspace": {"--cell", "--cueing"}, "robot": {"--cell"},
    "omct": {"--cueing", "--filter", "--cell"},
}


@pytest.mark.parametrize("command", sorted(USES))
def test_each_kind_of_file_has_one_flag_name_in_every_command(command):
    flags = _flags(_subparsers()[command])
    assert "--config" not in flags
    assert {f for f in flags if f in FILE_FLAGS} == USES[command]


@pytest.mark.parametrize("argv, dest", [
    (["cue", "x.csv", "--config", "c.toml"], "cueing"),
    (["run", "cruise-1c", "--config", "c.toml"], "cueing"),
    (["tune", "x.csv", "--out", "f.toml", "--config", "c.toml"], "tuning"),
    (["bridge", "--config", "c.toml"], "link"),
    (["motion", "--config", "c.toml"], "link"),
])
def test_the_former_config_flag_is_taken_under_its_new_name_with_a_warning(argv, dest, capsys):
    args = build_parser().parse_args(argv)
    assert getattr(args, dest) == "c.toml"
    now = {"cueing": "--cueing", "tuning": "--tuning", "link": "--link"}[dest]
    assert capsys.readouterr().err == f"robocue: warning: --config is now {now}\n"
