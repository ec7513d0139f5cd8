from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from bt_exec.cli import main
from tests.conftest import WORLDS

REPAIRABLE = ["obstruction", "other_table", "hands_full"]


@pytest.mark.parametrize("engine", ["pyperplan", "fast-downward"])
@pytest.mark.parametrize("name", REPAIRABLE)
def test_repair_solves_the_shipped_failure_worlds(name: str, engine: str, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["repair", "--world", str(WORLDS / f"{name}.yaml"), "--engine", engine, "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["executable"] is False and out["valid"] is True and out["engine"] == engine
    assert out["repair"] and all(len(t) == 3 for t in out["repair"])
    assert out["time_s"] > 0 and out["reason"]["kind"]


@pytest.mark.parametrize("engine", ["pyperplan", "fast-downward"])
def test_unsolvable_world_exits_1_with_a_reason(engine: str, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["repair", "--world", str(WORLDS / "unsolvable.yaml"), "--engine", engine, "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["repair"] is None and out["repair_status"] == "failed" and out["repair_reason"]


def test_text_output_lists_the_repair(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["repair", "--world", str(WORLDS / "obstruction.yaml")]) == 0
    out = capsys.readouterr().out
    assert "obstructed by 'pepper'" in out and "1. pepper grasp pepper" in out and "validator: valid" in out


def test_executable_behaviour_needs_no_repair(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["repair", "--world", str(WORLDS / "obstruction.yaml"), "--behaviour", "bowl grasp bowl", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["executable"] is True and out["repair"] is None


@pytest.mark.parametrize("behaviour, text", [
    ("milk carton fly bowl", "no verb"),
    ("spoon grasp spoon", "'spoon' is not in the world"),
    ("milk carton grasp bowl", "takes one object"),
])
def test_bad_behaviour_is_a_one_line_error(behaviour: str, text: str, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["repair", "--world", str(WORLDS / "obstruction.yaml"), "--behaviour", behaviour])
    err = capsys.readouterr().err
    assert code == 2 and text in err and err.count("\n") == 1 and err.startswith("bt-exec: error: --behaviour")


def test_bad_world_file_is_one_line_without_traceback(tmp_path: Path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("behaviour: milk grasp milk\ntables: [table]\nrobot: {at: table}\nobjects:\n"
                 "  - {name: milk, category: beverage, on: table}\n")
    proc = subprocess.run([sys.executable, "-m", "bt_exec.cli", "repair", "--world", str(f)],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (f"bt-exec: error: {f}: objects[0].category: unknown category 'beverage'; "
                                   "expected one of toy, toy box, pot, sprinkler, bread, plate, toaster, bowl, cereal, "
                                   "milk, shaker, squeezer, drink, sauce, container, place, other")
    assert "Traceback" not in proc.stderr


def test_dump_pddl(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["repair", "--world", str(WORLDS / "obstruction.yaml"), "--dump-pddl", str(tmp_path)]) == 0
    assert (tmp_path / "problem.pddl").exists() and (tmp_path / "domain.pddl").exists()


def test_memory_subcommands_take_their_own_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the README's `bt-exec memory generate --out data`: options right after the subcommand
    assert main(["memory", "generate", "--out", str(tmp_path), "--size", "100", "--held-out-size", "20"]) == 0
    assert len((tmp_path / "train.tsv").read_text().splitlines()) == 90
    assert len((tmp_path / "phrasing.tsv").read_text().splitlines()) == 20
    with pytest.raises(SystemExit):
        main(["memory", "train", "--no-such-option"])
    assert "unrecognized arguments: --no-such-option" in capsys.readouterr().err
