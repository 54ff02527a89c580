"""`adr task` on the command line: the subcommand, a headless dry run, refusals."""

import argparse
import json
import subprocess
import sys

import numpy as np

import adr
from adr.recording import write_recording
from adr.task import read_trials
from adr.task.cli import add_command, main

QUICK = ["--training-targets", "2", "--targets", "3", "--hold", "0.3", "--timeout", "2"]


def parse(argv):
    ap = argparse.ArgumentParser(prog="adr")
    add_command(ap.add_subparsers(dest="command", required=True))
    return ap.parse_args(argv)


def test_subcommand_is_added_with_its_runner(tmp_path):
    args = parse(["task", "--participant", "P01", "--out", str(tmp_path)])
    assert args.command == "task" and callable(args.run)
    assert args.input == "joystick" and args.hold == 2.0 and args.targets is None


def test_scripted_headless_dry_run_completes_the_protocol(tmp_path, capsys):
    args = parse(
        [
            "task",
            "--participant",
            "P01",
            "--out",
            str(tmp_path),
            "--input",
            "scripted",
            "--headless",
            *QUICK,
        ]
    )
    assert args.run(args) == 0
    out = capsys.readouterr().out
    assert "status: training done, baseline done, ADR done, ADR_s done" in out
    assert len(read_trials(tmp_path / "trials.csv")["trial"]) == 2 + 3 * 3
    session = json.loads((tmp_path / "session.json").read_text())
    assert session["runs"][0]["input"] == "scripted"


def test_resume_with_other_rules_exits_with_a_message(tmp_path, capsys):
    base = [
        "--participant",
        "P01",
        "--out",
        str(tmp_path),
        "--input",
        "scripted",
        "--headless",
        "--phase",
        "training",
        *QUICK,
    ]
    assert main(base) == 0
    assert main([*base, "--hold", "0.4"]) == 2
    err = capsys.readouterr().err
    assert "adr task: error:" in err and "--hold: started with 0.3, now 0.4" in err


def test_headless_needs_a_replay_or_scripted_input(tmp_path, capsys):
    assert main(["--participant", "P01", "--out", str(tmp_path), "--headless"]) == 2
    assert "only works with --input replay or --input scripted" in capsys.readouterr().err


def test_replay_runs_until_the_recording_ends(tmp_path, capsys):
    rec = tmp_path / "rec.csv"
    write_recording(rec, np.zeros((150, 3)), np.arange(150) / 60)  # 2.5 s: 2 trials need 4
    code = main(
        [
            "--participant",
            "P01",
            "--out",
            str(tmp_path / "s"),
            "--input",
            "replay",
            "--replay",
            str(rec),
            "--headless",
            "--phase",
            "training",
            *QUICK,
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "no more samples" in out and "training partial" in out


def test_map_options_reach_the_map_build(tmp_path):
    assert (
        main(
            [
                "--participant",
                "P01",
                "--out",
                str(tmp_path),
                "--input",
                "scripted",
                "--headless",
                "--phase",
                "baseline",
                "--map-option",
                "lookup=bilinear",
                "--map-option",
                "max_gain=null",
                "--map-option",
                "resolution=40",
                *QUICK,
            ]
        )
        == 0
    )
    remap = adr.RemapSet.load(tmp_path / "map.npz")
    assert remap.options["lookup"] == "bilinear" and remap.options["max_gain"] is None
    assert remap.table.shape[1] == 40
    session = json.loads((tmp_path / "session.json").read_text())
    assert session["options"]["map_options"] == {
        "lookup": "bilinear",
        "max_gain": None,
        "resolution": 40,
    }


def test_module_entry_point_prints_help():
    proc = subprocess.run(
        [sys.executable, "-m", "adr.task", "--help"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0 and "--participant" in proc.stdout and "--phase" in proc.stdout


def test_paper_mode_builds_the_map_as_the_paper_did(tmp_path, capsys):
    from adr.task.conditions import PAPER_MAP_OPTIONS

    argv = ["--participant", "P01", "--out", str(tmp_path), "--input", "scripted", "--headless"]
    assert main([*argv, *QUICK, "--paper"]) == 0
    session = json.loads((tmp_path / "session.json").read_text())
    assert session["options"]["map_options"] == PAPER_MAP_OPTIONS
    o = adr.RemapSet.load(tmp_path / "map.npz").options
    assert o["twist"] == "keep" and o["max_gain"] is None and o["lookup"] == "nearest"
    assert o["blend"] == 0.0 and o["resolution"] == 160 and o["z_bins"] == 5


def test_paper_mode_refuses_a_contradicting_map_option(tmp_path, capsys):
    argv = ["--participant", "P01", "--out", str(tmp_path), "--input", "scripted", "--headless"]
    assert main([*argv, *QUICK, "--paper", "--map-option", "max_gain=2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("adr task: error: --paper") and "max_gain=2" in err
    assert not (tmp_path / "session.json").exists()
