"""Bad input never gives a traceback: every CLI option and configuration field given bad values, malformed
configuration files, unknown keys, wrong types. Each must end with a one-line message that names the field, the
value and what is allowed, and a non-zero exit."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import zipfile

import pytest

from cosim import cli, config, paths
from cosim.errors import UserError
from cosim.nodes import runconfig

# (argv, field, value): field and value must appear in the message (the field as option or as config name)
RUN = ["run", "--duration", "0.01", "--quiet"]
BAD_COMMANDS = [
    (RUN + ["--density", "0.5"], "density", "0.5"),
    (RUN + ["--density", "abc"], "density", "abc"),
    (RUN + ["--density", "-0.1"], "density", "-0.1"),
    (RUN + ["--density", "nan"], "density", "nan"),
    (RUN + ["--obstacles", "-1"], "obstacle", "-1"),
    (RUN + ["--obstacles", "1.5"], "obstacle", "1.5"),
    (RUN + ["--seed", "-1"], "seed", "-1"),
    (RUN + ["--seed", "x"], "seed", "x"),
    (RUN + ["--seed", str(2**63)], "seed", str(2**63)),
    (RUN + ["--world", "moon"], "world", "moon"),
    (RUN + ["--plant", "jet"], "plant", "jet"),
    (["run", "--quiet", "--duration", "0"], "duration", "0"),
    (["run", "--quiet", "--duration", "-1"], "duration", "-1"),
    (["run", "--quiet", "--duration", "inf"], "duration", "inf"),
    (["run", "--quiet", "--duration", "1e9"], "duration", "1000000000"),
    (RUN + ["--step", "0"], "step", "0"),
    (RUN + ["--step", "0.05"], "step", "0.05"),
    (RUN + ["--step", "2000"], "step", "2000"),
    (RUN + ["--step", "1e306"], "step", "1e+306"),  # finite, but no count of microseconds
    (RUN + ["--step", "999.99999"], "step", "999.99999"),  # 5 decimals, not rounded to 1000
    (["run", "--quiet", "--duration", "1e-9"], "duration", "1e-09"),  # less than 1 us: a run of no step
    (RUN + ["--delay-sensor", "-1"], "delay", "-1"),
    (RUN + ["--delay-sensor", "1001"], "delay", "1001"),
    (RUN + ["--delay-sensor", "0.0001"], "delay", "0.0001"),
    (RUN + ["--delay-motor", "nan"], "delay", "nan"),
    (RUN + ["--jitter", "-1"], "jitter", "-1"),
    (RUN + ["--jitter-dist", "cauchy"], "jitter", "cauchy"),
    (RUN + ["--jitter-path", "up"], "jitter", "up"),
    (RUN + ["--loss", "1.5"], "loss", "1.5"),
    (RUN + ["--loss", "-0.1"], "loss", "-0.1"),
    (RUN + ["--loss-path", "up"], "loss", "up"),
    (RUN + ["--bandwidth", "0"], "bandwidth", "0"),
    (RUN + ["--bandwidth", "-5"], "bandwidth", "-5"),
    (RUN + ["--fmi", "4"], "fmi", "4"),
    (RUN + ["--network", "loihi"], "network", "loihi"),
    (RUN + ["--profile", "mine"], "profile", "mine"),
    (RUN + ["--input-mode", "spikes"], "input", "spikes"),
    (RUN + ["--param", "nonsense"], "param", "nonsense"),
    (RUN + ["--param", "tau_fac=abc"], "tau_fac", "abc"),
    (RUN + ["--param", "tau_fac=1e9"], "tau_fac", "1000000000"),
    (RUN + ["--param", "no_such_param=1"], "no_such_param", "no_such_param"),
    (RUN + ["--param", "seed=3"], "seed", "3"),  # would override --seed unrecorded (FMU) or crash (C core)
    (RUN + ["--param", "input_mode=1", "--fmi", "c"], "input_mode", "1"),
    (RUN + ["--param", "network=1"], "network", "1"),
    (RUN + ["--param", "event_capacity=-1"], "event_capacity", "-1"),  # sized the FMU's arrays before the check
    (RUN + ["--param", "et_mot_target=99"], "et_mot_target", "99"),  # the FMU's reason, not only its status
    (RUN + ["--param", "et_mot_target=99", "--fmi", "2"], "et_mot_target", "99"),
    (RUN + ["--mode", "quantum"], "mode", "quantum"),
    (RUN + ["--transport", "pigeon"], "transport", "pigeon"),
    (RUN + ["--brain-node", "java"], "brain-node", "java"),
    (RUN + ["--mode", "distributed", "--fmi", "3", "--brain-node", "c"], "brain", "c"),
    (RUN + ["--mode", "realtime", "--realtime-factor", "0"], "real-time", "0"),
    (RUN + ["--mode", "realtime", "--realtime-factor", "1000"], "real-time", "1000"),
    # options the mode or the world would ignore
    (RUN + ["--attach"], "attach", "in-process"),
    (RUN + ["--mode", "distributed", "--realtime-factor", "2"], "realtime-factor", "distributed"),
    (RUN + ["--world", "gaps", "--density", "0.2"], "density", "0.2"),
    (RUN + ["--world", "box", "--obstacles", "3"], "obstacles", "3"),
    (["bench", "nonsense"], "benchmark", "nonsense"),
    (["experiment", "nonsense"], "NAME", "nonsense"),
    (["experiment", "clutter", "--quick", "--runs", "0"], "runs", "0"),
    (["experiment", "clutter", "--quick", "--workers", "0"], "workers", "0"),
    (["experiment", "clutter", "--quick", "--analyse-only", "--out", "{tmp}/sweep", "--workers", "100000"], "workers",
     "100000"),  # each a process
    (["experiment", "clutter", "--quick", "--analyse-only", "--out", "{tmp}/sweep", "--runs", "100000000"], "runs",
     "100000000"),  # the plan alone: MemoryError
    (["replay", "/nonexistent/run.lcmlog"], "log", "/nonexistent/run.lcmlog"),
    # {tmp}: the test's folder with the files of _input_files
    (["replay", "{tmp}/random.lcmlog"], "LCM log", "random.lcmlog"),  # lcm reads any file as an empty log
    (["replay", "{tmp}/random.lcmlog", "--to-lcm"], "LCM log", "random.lcmlog"),  # lcm-logplayer: exit 1
    (["replay", ""], "log", "'.'"),
    (["replay", "{tmp}/run.lcmlog", "--to-lcm", "--step", "5"], "step", "5"),  # ignored before
    (["replay", "{tmp}/run.lcmlog", "--speed", "4"], "speed", "4"),
    (["replay", "{tmp}/metadata_list.lcmlog"], "RUN_METADATA", "[1, 2]"),
    (["replay", "{tmp}/period_text.lcmlog"], "period_us", "x"),
    (["replay", "{tmp}/step_null.lcmlog"], "step_ms", "None"),
    (["replay", "{tmp}/run.lcmlog", "--duration", "inf"], "duration", "inf"),
    (["replay", "{tmp}/run.lcmlog", "--duration", "1e308"], "duration", "1e+308"),
    (["replay", "{tmp}/run.lcmlog", "--out", "{tmp}/folder"], "out", "folder"),
    (["replay", "{tmp}/run.lcmlog", "--out", "{tmp}/fifo"], "out", "fifo"),  # the rename would replace it
    (["replay", "{tmp}/run.lcmlog", "--out", "{tmp}/../{name}/run.lcmlog"], "out", "run.lcmlog"),  # the log lost
    (["experiment", "clutter", "--quick", "--analyse-only", "--out", "{tmp}/folder_with_a_file"], "out",
     "folder_with_a_file"),  # runs/, tables and results.json were added to it
    (["world-mjcf", "--out", "{tmp}/folder"], "out", "folder"),
    (["world-mjcf", "--out", "{tmp}/fifo"], "out", "fifo"),  # as root, --out /dev/null replaced the device
    (["world-mjcf", "--out", "{tmp}/file/world.xml"], "out", "file"),
    (["world-figures", "--out", "{tmp}/file"], "out", "file"),
    # a name over 255 bytes (the OS: ENAMETOOLONG), a path that is not UTF-8 (as the OS hands over b"\xff")
    (RUN + ["--out", "{tmp}/" + "x" * 300], "out", "x" * 300),
    (RUN + ["--out", "{tmp}/\udcff"], "out", "\\udcff"),  # LCM's log writer: UnicodeEncodeError
    (["world-mjcf", "--out", "{tmp}/" + "x" * 300], "out", "x" * 300),
    (["replay", "{tmp}/run.lcmlog", "--out", "{tmp}/" + "x" * 300], "out", "x" * 300),
    (["replay", "{tmp}/" + "x" * 300], "log", "x" * 300),
    (["log", "{tmp}/" + "x" * 300, "--duration", "0.3"], "log", "x" * 300),
    (["fmu", "info", "--file", "{tmp}/" + "x" * 300], "file", "x" * 300),
    (["experiment", "clutter", "--quick", "--analyse-only", "--out", "{tmp}/\udcff"], "out", "\\udcff"),
    (["spy", "--text", "--interval", "0"], "interval", "0"),
    (["spy", "--text", "--duration", "-1"], "duration", "-1"),
    (["spy", "--text", "--interval", "nan", "--duration", "0.5", "--lcm-url", "memq://"], "interval", "nan"),
    (["spy", "--text", "--channels", "[", "--lcm-url", "memq://"], "channels", "["),  # lcm's subscribe: None
    (["spy", "--text", "--channels", "", "--lcm-url", "memq://"], "channels", "''"),
    (["spy", "--screenshot", "{tmp}/folder"], "screenshot", "folder"),
    (["spy", "--channels", "EVENTS"], "channels", "EVENTS"),  # the lcm-spy window ignored it
    (["spy", "--screenshot", "{tmp}/x.png", "--interval", "2"], "interval", "2"),
    (["log", "{tmp}/new.lcmlog", "--channels", "[", "--duration", "0.3"], "channels", "["),  # logged nothing
    (["log", "{tmp}/folder", "--force", "--duration", "0.3"], "log", "folder"),
    (["log", "{tmp}/fifo", "--force", "--duration", "0.3"], "log", "fifo"),
    (["spy", "--text", "--duration", "0.3", "--lcm-url", "udpm://239.255.76.67:7667?ttl=abc"], "ttl", "abc"),
    (["log", "{tmp}/new.lcmlog", "--lcm-url", "garbage"], "lcm-url", "garbage"),
    (["log", "{tmp}/new.lcmlog", "--lcm-url", "memq://", "--duration", "0.3"], "lcm-url", "memq://"),  # logs nothing
    (["spy", "--text", "--lcm-url", "memq://", "--duration", "0.3"], "lcm-url", "memq://"),  # sees nothing
    (["replay", "{tmp}/run.lcmlog", "--to-lcm", "--lcm-url", "memq://"], "lcm-url", "memq://"),
    (RUN + ["--transport", "udpm", "--lcm-url", "udpm://239.255.76.67:7667?bogus=1"], "option", "bogus"),
    (RUN + ["--transport", "udpm", "--lcm-url", "udpm://10.0.0.1:7667"], "address", "10.0.0.1"),
    (RUN + ["--transport", "udpm", "--lcm-url", "udpm://239.255.76.67:99999"], "port", "99999"),
    (RUN + ["--transport", "udpm", "--lcm-url", "file://{tmp}/bus.log?mode=w"], "lcm_url", "file://"),  # no replies
    (["log", "/tmp/x.lcmlog", "--duration", "-1"], "duration", "-1"),
    (["world-mjcf", "--world", "moon", "--out", "/tmp/x.xml"], "world", "moon"),
    (["world-mjcf", "--world", "clutter", "--density", "5", "--out", "/tmp/x.xml"], "density", "5"),
    (["world-mjcf", "--seed", "x", "--out", "/tmp/x.xml"], "seed", "x"),
    (["world-mjcf", "--robot", "tank", "--out", "/tmp/x.xml"], "robot", "tank"),
    (["world-mjcf", "--world", "box", "--gap-width", "3", "--out", "{tmp}/w.xml"], "gap-width", "box"),  # ignored
    (["world-mjcf", "--world", "gaps", "--density", "0.2", "--out", "{tmp}/w.xml"], "density", "gaps"),
    (["nodes", "--for", "-1"], "for", "-1"),
    (["nodes", "--for", "1", "--attach"], "attach", "nodes"),  # ignored by the node set
    (["nodes", "--for", "1", "--realtime-factor", "2"], "realtime-factor", "nodes"),
    (["fmu", "info", "/nonexistent.fmu"], "fmu", "/nonexistent.fmu"),
    (["fmu", "info", "--file", "{tmp}/random.lcmlog"], "file", "random.lcmlog"),  # BadZipFile
    (["fmu", "validate", "--file", "{tmp}/empty.zip"], "modelDescription.xml", "empty.zip"),  # KeyError
    (["fmu", "info", "--file", "{tmp}/not_xml.fmu"], "modelDescription.xml", "not_xml.fmu"),
    (["experiment", "clutter", "--quick", "--quiet", "--scheduler", "garbage", "--out", "{tmp}/sweep"], "scheduler",
     "garbage"),  # ValueError from Dask
    (["experiment", "clutter", "--quick", "--quiet", "--analyse-only", "--out", "{tmp}/damaged"], "sweep.json",
     "damaged"),  # JSONDecodeError
]


def _log(path, config_json: str | None) -> None:
    """An LCM log of a run: its metadata (config_json, if given) and two empty event packets."""
    import gapfinder
    import lcm

    log = lcm.EventLog(str(path), "w", overwrite=True)
    if config_json is not None:
        meta = gapfinder.run_metadata_t()
        meta.config_json = config_json
        log.write_event(0, "RUN_METADATA", meta.encode())
    for seq in range(2):
        packet = gapfinder.event_packet_t()
        packet.utime, packet.seq = seq * 5000, seq
        log.write_event(seq * 5000, "EVENTS", packet.encode())
    log.close()


def _input_files(tmp) -> None:
    (tmp / "random.lcmlog").write_bytes(bytes(range(7, 256, 3)))
    (tmp / "folder").mkdir()
    (tmp / "folder_with_a_file").mkdir()
    (tmp / "folder_with_a_file" / "notes.txt").write_text("not a sweep")
    (tmp / "file").write_text("a file, not a folder")
    os.mkfifo(tmp / "fifo")
    config = {"config": {"world": {"camera": {"period_us": 5000}}, "step_ms": 5.0}}
    _log(tmp / "run.lcmlog", json.dumps(config))
    _log(tmp / "metadata_list.lcmlog", "[1, 2]")
    _log(tmp / "period_text.lcmlog", json.dumps({"config": {"world": {"camera": {"period_us": "x"}}}}))
    _log(tmp / "step_null.lcmlog", json.dumps({"config": {"step_ms": None}}))
    with zipfile.ZipFile(tmp / "empty.zip", "w"):
        pass
    with zipfile.ZipFile(tmp / "not_xml.fmu", "w") as archive:
        archive.writestr("modelDescription.xml", "<fmiModelDescription")
    (tmp / "damaged" / "runs").mkdir(parents=True)
    (tmp / "damaged" / "sweep.json").write_text('{"runs": {"clutter-0')  # cut off mid-write


def _names(field: str) -> list[str]:
    bare = field.lstrip("-")
    return [bare, bare.replace("-", "_"), bare.replace("_", "-")]


def _check_message(message: str, field: str, value: str) -> None:
    lines = message.strip().splitlines()
    assert "Traceback" not in message, message
    assert len(lines) == 1, message
    line = lines[0]
    assert any(n.lower() in line.lower() for n in _names(field)), f"field {field!r} not named: {line}"
    assert value.lower() in line.lower(), f"value {value!r} not named: {line}"
    # what is allowed: a range, a list of choices, a rule
    assert re.search(r"must|one of|choose from|within|expected|allowed|invalid|not |no such|unknown|cannot|"
                     r"does not exist|range|at least|at most|positive", line, re.I), line


def _id(argv: list[str]) -> str:
    """The command and its bad options (not RUN's), each cut to 40 characters."""
    return " ".join(a[:40] for a in (argv[0:1] + argv[4:] if argv[0] == "run" else argv))


@pytest.mark.parametrize("argv,field,value", BAD_COMMANDS, ids=[_id(a) for a, _, _ in BAD_COMMANDS])
def test_bad_command_line_gives_one_line_and_exit_2(argv, field, value, capfd, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing a missed check starts may write into the repository
    if any("{tmp}" in a for a in argv):
        _input_files(tmp_path)
        argv = [a.format(tmp=tmp_path, name=tmp_path.name) for a in argv]
    if argv[0] == "run" and "--out" not in argv:
        argv = argv + ["--out", str(tmp_path / "out")]
    try:
        code = cli.main(argv)
    except SystemExit as exit_:
        code = exit_.code
    captured = capfd.readouterr()  # the file descriptors: what liblcm or a child prints counts too
    assert code not in (0, None), f"accepted: {argv}\n{captured.out[-500:]}"
    _check_message(captured.err, field, value)


@pytest.mark.parametrize("damage", ["summary not json", "summary a list", "trajectory lost"])
def test_damaged_run_of_a_sweep_folder_is_named(damage, capfd, tmp_path, monkeypatch):
    from cosim.experiments import module

    monkeypatch.chdir(tmp_path)
    run = tmp_path / "runs" / module("clutter").plan("quick", None)[0].run_id
    run.mkdir(parents=True)
    (run / "summary.json").write_text({"summary not json": "{", "summary a list": "[]"}.get(damage, "{}"))
    code = cli.main(["experiment", "clutter", "--quick", "--quiet", "--analyse-only", "--out", str(tmp_path)])
    assert code == 2
    _check_message(capfd.readouterr().err, "summary.json" if damage.startswith("summary") else "trajectory.csv",
                   str(run))


def test_replay_of_a_log_damaged_after_some_events_says_so(capfd, tmp_path):
    path = tmp_path / "run.lcmlog"
    _log(path, json.dumps({"config": {"step_ms": 5.0}}))
    with path.open("ab") as log:
        log.write(bytes.fromhex("eda1da01") + bytes(20) + b"not an event")  # LCM's reader stops here
    code = cli.main(["replay", str(path), "--out", str(tmp_path / "motor.csv")])
    err = capfd.readouterr().err
    assert code == 0 and (tmp_path / "motor.csv").exists()
    assert re.search(rf"{re.escape(str(path))} is damaged: LCM's reader stops \d+ bytes before its end; replaying "
                     r"the 2 packets before that", err), err


def test_analyse_only_with_retry_failed_keeps_the_failed_runs(capfd, tmp_path, monkeypatch):
    from cosim.experiments import module

    monkeypatch.chdir(tmp_path)
    run = tmp_path / "runs" / module("clutter").plan("quick", None)[0].run_id
    run.mkdir(parents=True)
    (run / "FAILED").write_text("RuntimeError: a failure worth keeping\n")
    code = cli.main(["experiment", "clutter", "--quick", "--quiet", "--analyse-only", "--retry-failed", "--out",
                     str(tmp_path)])
    assert code == 2 and (run / "FAILED").exists()  # scan removed it, and nothing ran it again
    _check_message(capfd.readouterr().err, "retry-failed", "analyse-only")


def test_a_reader_that_goes_away_ends_the_command_quietly():
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "fmu", "info", "fmi3"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=paths.REPO)
    proc.stdout.close()  # as `cosim fmu info | head -1` does after its line
    stderr = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141 and stderr == "", stderr  # 128 + SIGPIPE, as a command the pipe killed


def test_the_largest_seed_the_configuration_allows_runs(capfd, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = cli.main(RUN + ["--seed", str(2**63 - 1), "--out", str(tmp_path / "run")])  # was: "must be an integer"
    assert code == 0, capfd.readouterr().err
    assert json.loads((tmp_path / "run" / "config.json").read_text())["config"]["brain"]["seed"] == 2**63 - 1


def _base() -> dict:
    return json.loads(runconfig.to_json(config.RunConfig()))


BAD_CONFIG_FILES = [
    ("not json {", "JSON", "not json"),
    ("[1, 2]", "object", "["),
    ('"text"', "object", '"'),
    ("null", "object", "null"),
]


@pytest.mark.parametrize("text,field,value", BAD_CONFIG_FILES)
def test_malformed_configuration_file(text, field, value):
    with pytest.raises(UserError) as err:
        runconfig.from_json(text)
    message = str(err.value)
    assert len(message.splitlines()) == 1 and field.lower() in message.lower(), message


def _mutations():
    base = _base()
    for key, good in base.items():
        if isinstance(good, dict):
            yield f"{key}.unknown", {**base, key: {**good, "no_such_field": 1}}, "no_such_field", "no_such_field"
            yield f"{key}=5", {**base, key: 5}, key, "5"
            for sub, subgood in good.items():
                if isinstance(subgood, (int, float, str)) and not isinstance(subgood, bool):
                    yield f"{key}.{sub}=[]", {**base, key: {**good, sub: []}}, sub, "[]"
            continue
        if isinstance(good, bool):
            yield f"{key}='yes'", {**base, key: "yes"}, key, "yes"
        elif isinstance(good, (int, float)):
            yield f"{key}='x'", {**base, key: "x"}, key, "x"
            yield f"{key}=[1]", {**base, key: [1]}, key, "[1]"
            yield f"{key}=-1e300", {**base, key: -1e300}, key, "-1e+300"
        elif isinstance(good, str):
            yield f"{key}=7", {**base, key: 7}, key, "7"
            yield f"{key}='??'", {**base, key: "??"}, key, "??"
    yield "unknown key", {**base, "warp_drive": True}, "warp_drive", "warp_drive"


MUTATIONS = list(_mutations())


@pytest.mark.parametrize("name,data,field,value", MUTATIONS, ids=[m[0] for m in MUTATIONS])
def test_wrong_type_or_unknown_key_in_configuration(name, data, field, value):
    text = json.dumps(data)
    try:
        runconfig.from_json(text)
    except UserError as err:
        _check_message(str(err), field, value)
        return
    pytest.fail(f"{name}: accepted {text}")


# (path of a field, bad value, value as the message shows it): nested fields the generic mutations do not reach
BAD_NESTED_VALUES = [
    ("brain.parameters", [], "[]"),
    ("brain.parameters", 5, "5"),
    ("world.start", 5, "5"),
    ("world.start", True, "True"),
    ("world.shading.light_direction", 1.5, "1.5"),
    ("world.camera.hfov_deg", True, "True"),
    ("world.camera.far_m", True, "True"),
    ("world.shading.sky", False, "False"),
    ("world.density", False, "False"),
    ("world.obstacle_count", True, "True"),
    ("world.camera.threshold_grey", 2**32 + 10, str(2**32 + 10)),  # a C int would see 10
    ("world.camera.subcolumns", 2**31, str(2**31)),  # terabytes of rays
    ("world.camera.width", 32767, "1073676289"),  # with height 32767: 8 GB per image
    ("step_ms", 10**400, "1" + "0" * 400),  # JSON's integers have no limit: OverflowError as a float
    ("world.camera.far_m", 10**400, "1" + "0" * 400),
]


@pytest.mark.parametrize("path,value,shown", BAD_NESTED_VALUES,
                         ids=[f"{p}={v!r}"[:60] for p, v, _ in BAD_NESTED_VALUES])
def test_bad_nested_configuration_value(path, value, shown):
    data = _base()
    *parents, leaf = path.split(".")
    node = data
    for key in parents:
        node = node[key]
    node[leaf] = value
    if leaf == "width":
        node["height"] = value
    with pytest.raises(UserError) as err:
        runconfig.from_json(json.dumps(data))
    _check_message(str(err.value), leaf, shown)


def test_configuration_file_of_bytes_that_are_not_text(tmp_path):
    path = tmp_path / "config.json"
    path.write_bytes(bytes(range(128, 256)))
    with pytest.raises(UserError) as err:
        runconfig.load(path)
    _check_message(str(err.value), "config", str(path))


@pytest.mark.parametrize("options,field,value", [
    (["--idle-timeout", "nan"], "idle-timeout", "nan"),  # waited for ever
    (["--idle-timeout", "-1"], "idle-timeout", "-1"),  # left every run at once
    (["--lcm-url", "memq://"], "lcm-url", "memq://"),  # met no master
])
def test_node_program_with_a_bad_option_exits_with_one_line(options, field, value, tmp_path):
    path = tmp_path / "config.json"
    path.write_text(runconfig.to_json(config.RunConfig(transport="udpm")))
    proc = subprocess.run([sys.executable, "-m", "cosim.nodes.world", "--config", str(path), "--run-id", "r",
                           *options], capture_output=True, text=True, timeout=30, cwd=paths.REPO)
    assert proc.returncode == 2
    _check_message(proc.stderr, field, value)


def test_node_with_a_bad_configuration_file_exits_with_one_line(tmp_path):
    path = tmp_path / "config.json"
    base = _base()
    path.write_text(json.dumps({**base, "brain": {**base["brain"], "seed": "zero"}}))
    proc = subprocess.run([sys.executable, "-m", "cosim.nodes.world", "--config", str(path)], capture_output=True,
                          text=True, timeout=60, cwd=paths.REPO)
    assert proc.returncode != 0
    _check_message(proc.stderr, "seed", "zero")
