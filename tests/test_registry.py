"""A controller of one's own, from outside the package: a file named on the command line, an
importable ``module:Class``, and an installed plugin package's entry point, each resolved the same
way by every command and by the process pool's workers (swarmnav.controllers.registry)."""

import csv
import os
import sys
from pathlib import Path

import pytest
import yaml

import swarmnav
from swarmnav.controllers import BUILTINS, controller_class, leaderboard_names, make_controller, paper_names
from swarmnav.controllers.registry import runs_in_compiled_loop
from swarmnav.testing import run_cli

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "my_controllers.py"


def test_a_file_named_on_the_command_line_runs_through_compare_on_a_process_pool(tmp_path):
    spec = f"{EXAMPLE}:Pursuit"
    done = run_cli("compare", "open", "--controllers", f"direct,{spec}", "--seeds", "2", "--workers", "2",
                   "--out", str(tmp_path / "cmp"), cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "on 2 worker processes" in done.stderr, done.stderr
    rows = {row["measure"]: row for row in csv.DictReader((tmp_path / "cmp" / "compare.csv").open())}
    assert rows["arrived"]["direct_n"] == rows["arrived"][f"{spec}_n"] == "2"
    assert float(rows["arrived"][f"{spec}_mean"]) == 1.0


def test_a_relative_file_path_is_resolved_where_it_was_named(tmp_path):
    (tmp_path / "mine.py").write_text(EXAMPLE.read_text())
    done = run_cli("run", "open", "--controller", "mine.py:CompiledPursuit", "--seed", "2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    ran = yaml.safe_load((tmp_path / "runs" / "open-mine.py-CompiledPursuit-2" / "scenario.yaml").read_text())
    # the run's own record names the file so that any process, in any folder, resolves it again
    assert ran["controller"]["name"] == f"{tmp_path / 'mine.py'}:CompiledPursuit"
    again = swarmnav.simulate(swarmnav.load_scenario(tmp_path / "runs" / "open-mine.py-CompiledPursuit-2" /
                                                     "scenario.yaml"))  # fmt: skip
    assert again.metrics["all_arrived"]


PLUGIN = '''
from swarmnav.controllers.direct import Direct


class Hover(Direct):
    """Direct's law under another name, from an installed package."""

    name = "hover"
'''


def _plugin_on_path(tmp_path: Path) -> dict:
    """A package ``hover_plugin`` as pip leaves one: its code and a dist-info folder whose
    entry_points.txt declares the controller in the group ``swarmnav.controllers``."""
    site = tmp_path / "site"
    (site / "hover_plugin").mkdir(parents=True)
    (site / "hover_plugin" / "__init__.py").write_text(PLUGIN)
    info = site / "hover_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: hover-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[swarmnav.controllers]\nhover = hover_plugin:Hover\n")
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), *sys.path])}


def test_an_installed_plugin_is_known_by_its_entry_point_name_everywhere(tmp_path):
    env = _plugin_on_path(tmp_path)
    done = run_cli("run", "--help", env=env)
    assert "hover" in done.stdout
    done = run_cli("compare", "open", "--controllers", "direct,hover", "--seeds", "2", "--workers", "2",
                   "--out", str(tmp_path / "cmp"), env=env, cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    rows = {row["measure"]: row for row in csv.DictReader((tmp_path / "cmp" / "compare.csv").open())}
    # the same law under two names: the same numbers, but for the time a decision took
    for measure, row in rows.items():
        if measure != "decision time":
            assert (row["hover_mean"], row["hover_n"]) == (row["direct_mean"], row["direct_n"]), measure


def test_module_and_class_resolves_an_importable_class():
    assert controller_class("swarmnav.controllers.direct:Direct") is controller_class("direct")


@pytest.mark.parametrize(
    ("name", "says"),
    [
        ("no_such_file.py:Mine", "no file no_such_file.py"),
        ("swarmnav.no_such_module:Mine", "cannot import module"),
        ("swarmnav.controllers.direct:Nope", "has no 'Nope'"),
        ("swarmnav.controllers.direct:DirectParams", "is not a swarmnav Controller"),
        ("nope", "unknown controller 'nope'"),
    ],
)
def test_a_name_that_does_not_resolve_is_refused_with_its_reason(tmp_path, name, says):
    done = run_cli("run", "open", "--controller", name, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert says in done.stderr and "--controller" in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert not list(tmp_path.iterdir())


def test_a_user_compiled_controller_runs_in_the_compiled_loop_and_matches_its_python_twin():
    scn = swarmnav.load_scenario("paper")
    compiled = make_controller(f"{EXAMPLE}:CompiledPursuit")
    assert runs_in_compiled_loop(compiled)
    assert not runs_in_compiled_loop(make_controller(f"{EXAMPLE}:Pursuit"))
    a = swarmnav.simulate(scn, f"{EXAMPLE}:Pursuit", seed=2)
    b = swarmnav.simulate(scn, compiled, seed=2)
    assert a.trajectory.equals(b.trajectory) and a.events == b.events


def test_a_subclass_that_changes_only_the_kernel_is_not_run_as_its_parent():
    from swarmnav.controllers.direct import Direct

    class Still(Direct):
        name = "still"

    Still.kernel = controller_class(f"{EXAMPLE}:CompiledPursuit").kernel
    # the same parameter tuple as direct's would make the compiled loop pick direct's kernel
    assert not runs_in_compiled_loop(Still())


def test_the_lists_that_name_controllers_are_derived_from_the_registry():
    assert set(leaderboard_names()) >= set(BUILTINS)
    assert set(paper_names()) == {"coaware", "coaware-literal", "forcefield"}
    assert all(controller_class(name).name == name for name in BUILTINS)


def test_a_controller_set_on_the_command_line_keeps_the_parameters_set_for_it(tmp_path):
    done = run_cli("run", "paper", "--controller", "coaware-literal", "--set",
                   "controller.params.out_of_view_rules=true", "--out", str(tmp_path / "r"))  # fmt: skip
    assert done.returncode == 0, done.stderr
    ran = yaml.safe_load((tmp_path / "r" / "scenario.yaml").read_text())
    assert ran["controller"]["name"] == "coaware-literal"
    assert ran["controller"]["params"]["out_of_view_rules"] is True
    done = run_cli("run", "paper", "--controller", "direct", "--set", "controller.params.out_of_view_rules=true",
                   "--out", str(tmp_path / "d"))  # fmt: skip
    assert done.returncode == 2 and "out_of_view_rules" in done.stderr, done.stderr
