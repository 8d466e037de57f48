"""Hostile input files, through the command line.

Given a malformed file (mission, config, signing key, flight log), every command that
reads it prints exactly one line on stderr (``carrot-mav CMD: error: FILE[:LINE][ item N]:
...``), nothing on stdout, logs nothing, shows no traceback and exits 2. The CLI runs
in-process (``carrot_mav.app.cli.main``) where no network is needed; a few real processes
confirm it with the real logging set-up. The malformed mission files are the corpus of
tests/test_mission_files.py (one or more of each kind), not a copy of it.

Commands that would talk to a vehicle get a serial device that does not exist: were a
bad file ever accepted, they would fail at once with exit 1, never wait on a network.
"""

from __future__ import annotations

import logging
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from carrot_mav.app.cli import main
from carrot_mav.files.mission_common import MAX_FILE_BYTES
from tests.sitl_helpers import ROOT
from tests.test_mission_files import MALFORMED, Bad, row, wpl

NO_LINK = "/dev/carrot-mav-no-such-port"
GOOD_MISSION = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"

# One or more of each kind of damage in the loaders' corpus.
KINDS = (
    # WPL text: structure, numbers, ranges, meaning, encoding
    "no_header.txt", "truncated_row.txt", "extra_field.txt", "non_numeric.txt", "nan_position.txt",
    "inf_param.txt", "lat_range.txt", "unknown_command.txt", "unknown_frame.txt", "jump_missing.txt",
    "float32_alt.txt", "binary.txt", "latin1.txt", "utf16.txt",
    # .plan JSON: syntax, types, missing keys, references, unsupported items
    "not_json.plan", "syntax_line5.plan", "top_array.plan", "missing_items.plan", "command_string.plan",
    "params_short.plan", "nan_literal.plan", "jump_unknown_id.plan", "structure_scan.plan", "null_turns.plan",
    "speed_range.plan",
    # YAML: syntax, unknown keys, types, aliases, duplicates
    "syntax.yaml", "unknown_item_key.yaml", "unknown_top_key.yaml", "string_number.yaml", "inf_alt.yaml",
    "billion_laughs.yaml", "duplicate_key.yaml", "empty.yaml",
    # neither format
    "notes.dat",
)
BY_NAME = {bad.name: bad for bad in MALFORMED}
HUGE = Bad("huge.txt", b"", "file is too large")
ABSENT = Bad("absent.plan", b"", "cannot read the file")
MISSION_CASES = [BY_NAME[name] for name in KINDS] + [HUGE, ABSENT]

# Every command that reads a mission file, and how it is given one.
MISSION_COMMANDS: dict[str, Callable[[Path, Path], list[str]]] = {
    "check": lambda f, tmp: ["check", str(f)],
    "simulate": lambda f, tmp: ["simulate", str(f)],
    "upload": lambda f, tmp: ["upload", "--connect", NO_LINK, "--timeout-s", "1", str(f)],
    "fly": lambda f, tmp: ["fly", "--connect", NO_LINK, "--mission", str(f)],
    "demo": lambda f, tmp: ["demo", "--mission", str(f), "--out", str(tmp / "demo-out")],
    "compare": lambda f, tmp: ["compare", str(f)],
    "sweep": lambda f, tmp: ["sweep", str(f), "--param", "lookahead_m=20:30:2"],
}


@pytest.fixture(scope="module")
def huge_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("huge") / HUGE.name
    with path.open("wb") as out:
        out.write(wpl(row(1)).encode())
        out.write(b"#" * MAX_FILE_BYTES)
    return path


def _write(bad: Bad, directory: Path, huge_file: Path) -> Path:
    if bad is HUGE:
        return huge_file
    path = directory / bad.name
    if bad is not ABSENT:
        path.write_bytes(bad.content if isinstance(bad.content, bytes) else bad.content.encode())
    return path


def _where(bad: Bad, path: Path) -> str:
    """The place the message must name: FILE, FILE:LINE, FILE item N or FILE:LINE item N."""
    where = str(path)
    if bad.line is not None:
        where += f":{bad.line}"
    if bad.item is not None:
        where += f" item {bad.item}"
    return where


@dataclass
class Outcome:
    code: int
    out: str
    err: str
    logged: list[str]


@pytest.fixture
def cli(capsys: pytest.CaptureFixture, caplog: pytest.LogCaptureFixture) -> Callable[[list[str]], Outcome]:
    """Run ``carrot-mav ARGV`` in-process; what it printed and logged (at the CLI's INFO level)."""
    caplog.set_level(logging.INFO)

    def run(argv: list[str]) -> Outcome:
        capsys.readouterr()
        caplog.clear()
        code = main(argv)
        out, err = capsys.readouterr()
        logged = [f"{r.levelname} {r.name}: {r.getMessage()}" for r in caplog.records if r.levelno >= logging.INFO]
        return Outcome(code, out, err, logged)

    return run


def assert_refused(outcome: Outcome, command: str, *fragments: str) -> str:
    """Exit 2, one line on stderr naming what is wrong, nothing else anywhere."""
    assert outcome.code == 2, outcome
    assert outcome.out == "", outcome
    assert outcome.logged == [], outcome
    assert "Traceback" not in outcome.err
    lines = outcome.err.splitlines()
    assert len(lines) == 1 and outcome.err.endswith("\n"), outcome.err
    line = lines[0]
    assert line.startswith(f"carrot-mav {command}: error: "), line
    for fragment in fragments:
        assert fragment in line, (fragment, line)
    return line


# -- mission files ------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", MISSION_CASES, ids=[bad.name for bad in MISSION_CASES])
def test_given_a_malformed_mission_file_when_any_command_reads_it_then_one_line_names_the_place(
        bad: Bad, cli, tmp_path: Path, huge_file: Path) -> None:
    path = _write(bad, tmp_path, huge_file)
    for command, argv in MISSION_COMMANDS.items():
        outcome = cli(argv(path, tmp_path))
        assert_refused(outcome, command, _where(bad, path) + ": ", bad.fragment)
    assert not (tmp_path / "demo-out").exists()  # demo refused before starting anything


SUITE_CASES = ["truncated_row.txt", "params_short.plan", "unknown_item_key.yaml"]


@pytest.mark.parametrize("name", SUITE_CASES)
def test_given_a_suite_directory_holding_a_malformed_file_then_compare_names_that_file(name: str, cli,
                                                                                        tmp_path: Path) -> None:
    bad = BY_NAME[name]
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "README.txt").write_text("not a mission, ignored by design\n")
    good = suite / "z_good.yaml"
    good.write_bytes(GOOD_MISSION.read_bytes())
    path = _write(bad, suite, Path())
    outcome = cli(["compare", str(suite)])
    assert_refused(outcome, "compare", _where(bad, path) + ": ", bad.fragment)


# -- a mission file whose embedded config is wrong ----------------------------------------------

EMBEDDED = {
    "bad_value": ("config: {guidance: {lookahead_m: -1}}\n", "guidance.lookahead_m: must be > 0"),
    "unknown_section": ("config: {guidanc: {lookahead_m: 10}}\n", "guidanc: unknown section"),
    "unknown_key": ("config: {guidance: {look_ahead_m: 10}}\n", "guidance.look_ahead_m: unknown setting"),
}
CONFIG_COMMANDS = ("check", "simulate", "fly", "demo", "compare", "sweep")


@pytest.mark.parametrize("case", list(EMBEDDED))
def test_given_a_mission_with_a_bad_embedded_config_then_the_error_names_the_mission_file(
        case: str, cli, tmp_path: Path) -> None:
    head, fragment = EMBEDDED[case]
    path = tmp_path / "with_config.yaml"
    path.write_text(head + GOOD_MISSION.read_text())
    for command in CONFIG_COMMANDS:
        outcome = cli(MISSION_COMMANDS[command](path, tmp_path))
        assert_refused(outcome, command, fragment, str(path))


# -- config files -------------------------------------------------------------------------------

CONFIGS: dict[str, tuple[bytes | None, str]] = {
    "syntax": (b"guidance:\n  lookahead_m: [1,\n", ":3: not valid YAML"),
    "top_list": (b"- guidance\n", "the top level must be a mapping"),
    "section_list": (b"guidance: [1, 2]\n", "guidance: must be a mapping"),
    "unknown_section": (b"guidence:\n  k1: 1\n", "guidence: unknown section"),
    "unknown_key": (b"guidance:\n  lookahead: 30\n", "guidance.lookahead: unknown setting"),
    "wrong_type": (b"guidance:\n  lookahead_m: far\n", "guidance.lookahead_m: must be a number"),
    "bool_for_number": (b"guidance:\n  k1: true\n", "guidance.k1: must be a number"),
    "out_of_range": (b"guidance:\n  bank_limit_deg: 95\n", "guidance.bank_limit_deg: must be in (0, 80]"),
    "not_finite": (b"companion:\n  stale_timeout_s: .nan\n", "companion.stale_timeout_s: must be finite"),
    "bad_choice": (b"companion:\n  output: warp\n", "companion.output: must be one of"),
    "not_utf8": (b"guidance:\n  k1: \xff\xfe\n", "not a UTF-8 text file"),
    "absent": (None, "cannot read"),
}


@pytest.mark.parametrize("case", list(CONFIGS))
def test_given_a_malformed_config_file_then_one_line_names_the_file_and_key(case: str, cli,
                                                                            tmp_path: Path) -> None:
    content, fragment = CONFIGS[case]
    config = tmp_path / f"{case}.yaml"
    if content is not None:
        config.write_bytes(content)
    for command in CONFIG_COMMANDS:
        outcome = cli([*MISSION_COMMANDS[command](GOOD_MISSION, tmp_path), "--config", str(config)])
        assert_refused(outcome, command, str(config), fragment)


# -- signing key files --------------------------------------------------------------------------

KEYS: dict[str, tuple[bytes | None, str]] = {
    "empty": (b"", "empty passphrase"),
    "blank": (b" \n\t\n", "empty passphrase"),
    "not_utf8": (b"\xff\xfe\x00secret", "cannot read it"),
    "absent": (None, "cannot read it"),
    "directory": (None, "cannot read it"),
}
KEY_COMMANDS: dict[str, Callable[[Path, Path], list[str]]] = {
    "fly": lambda key, tmp: ["fly", "--connect", NO_LINK, "--mission", str(GOOD_MISSION),
                             "--signing-key-file", str(key)],
    "upload": lambda key, tmp: ["upload", "--connect", NO_LINK, "--signing-key-file", str(key), str(GOOD_MISSION)],
    "download": lambda key, tmp: ["download", "--connect", NO_LINK, "--signing-key-file", str(key),
                                  "-o", str(tmp / "out.plan")],
}


@pytest.mark.parametrize("case", list(KEYS))
def test_given_an_unusable_signing_key_file_then_one_line_names_it(case: str, cli, tmp_path: Path) -> None:
    content, fragment = KEYS[case]
    key = tmp_path / f"{case}.key"
    if case == "directory":
        key.mkdir()
    elif content is not None:
        key.write_bytes(content)
    for command, argv in KEY_COMMANDS.items():
        outcome = cli(argv(key, tmp_path))
        assert_refused(outcome, command, f"signing key file {key}", fragment)
    assert not (tmp_path / "out.plan").exists()


# -- flight logs (plot) -------------------------------------------------------------------------

HEADER = "time_s,north_m,east_m,xtrack_m\n"
LOGS: dict[str, tuple[bytes | None, str]] = {
    "absent": (None, ": cannot read"),
    "empty": (b"", ": not a carrot-mav flight log"),
    "not_a_log": (b"QGC WPL 110\n0\t0\t0\t16\n", ": not a carrot-mav flight log"),
    "binary": (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", ": not a UTF-8 text file"),
    "no_rows": (HEADER.encode(), ": the log has no rows"),
    "short_row": ((HEADER + "1,2,3,4\n2,3\n").encode(), ":3: 2 fields, the header has 4"),
    "not_a_number": ((HEADER + "1,2,3,4\n2,north,3,4\n").encode(), ":3: column north_m: 'north' is not a number"),
    "nul_byte": ((HEADER + "1,2\x00,3,4\n").encode(), ":2: column north_m"),
    "huge_field": ((HEADER + '1,"' + "9" * 200_000 + '",3,4\n').encode(), ":2: not a readable CSV line"),
    "missing_column": (b"time_s,north_m,east_m\n1,2,3\n", ":1: the header lacks column(s) xtrack_m"),
    "half_legs": ((HEADER.strip() + ",leg_kind\n1,2,3,4,line\n").encode(), ":1: the header lacks column(s) leg_a"),
}


@pytest.mark.parametrize("case", list(LOGS))
def test_given_a_malformed_flight_log_then_plot_names_the_file_and_line(case: str, cli, tmp_path: Path) -> None:
    content, fragment = LOGS[case]
    log = tmp_path / f"{case}.csv"
    if content is not None:
        log.write_bytes(content)
    outcome = cli(["plot", str(log), "-o", str(tmp_path / "track.png")])
    assert_refused(outcome, "plot", str(log) + fragment)
    assert not (tmp_path / "track.png").exists()


def test_given_a_plot_that_cannot_be_written_then_plot_says_so_in_one_line(cli, tmp_path: Path) -> None:
    log = tmp_path / "ok.csv"
    log.write_text(HEADER + "0,0,0,0\n1,10,0,0.5\n")
    blocker = tmp_path / "file"
    blocker.write_text("a file where a directory should be")
    outcome = cli(["plot", str(log), "-o", str(blocker / "track.png")])
    assert_refused(outcome, "plot", str(blocker / "track.png"), "cannot write the plot")


# -- the same, as real processes with the real logging set-up -----------------------------------


def test_real_processes_print_exactly_one_line_and_exit_2(tmp_path: Path) -> None:
    """Given bad files, when fly, upload, demo and plot run as processes, then one stderr line each;
    given a closed stdout, a command stops quietly."""
    bad = BY_NAME["truncated_row.txt"]
    mission = _write(bad, tmp_path, Path())
    config = tmp_path / "bad.yaml"
    config.write_bytes(CONFIGS["unknown_key"][0])
    key = tmp_path / "empty.key"
    key.write_bytes(b"")
    runs = {
        "fly": (["fly", "--connect", NO_LINK, "--mission", str(mission)], _where(bad, mission)),
        "upload": (["upload", "--connect", "udpin:127.0.0.1:0", "--signing-key-file", str(key), str(GOOD_MISSION)],
                   f"signing key file {key}"),
        "demo": (["demo", "--config", str(config), "--out", str(tmp_path / "d")], str(config)),
        "plot": (["plot", str(config), "-o", str(tmp_path / "p.png")], str(config)),
    }
    procs = {name: subprocess.Popen([sys.executable, "-m", "carrot_mav.app.cli", *argv], cwd=ROOT, text=True,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
             for name, (argv, _) in runs.items()}
    # and a reader that goes away at once (`carrot-mav check F | head -0`): no traceback either
    piped = subprocess.Popen([sys.executable, "-m", "carrot_mav.app.cli", "check", str(GOOD_MISSION)], cwd=ROOT,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    piped.stdout.close()
    _, err = piped.communicate(timeout=60)
    assert err == b"" and piped.returncode == 1
    for name, proc in procs.items():
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 2, (name, err)
        assert out == "" and "Traceback" not in err
        assert len(err.splitlines()) == 1, (name, err)
        assert err.startswith(f"carrot-mav {name}: error: ") and runs[name][1] in err, err
