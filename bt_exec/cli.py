"""The `bt-exec` command line.  The only place errors become exit codes:
0 success, 1 a normal failure (expectations failed, no repair exists), 2 bad
input, 3 a crash inside the project (one line on stderr; with `run --out`,
the traceback in the run folder's crash.txt).  Also the only place that
sets process-wide things: log levels, torch's thread count, Python's thread
switch interval."""

from __future__ import annotations

import argparse
import atexit
import importlib
import json
import logging
import os
import re
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import py_trees

from bt_exec.api import check_scenario
from bt_exec.backends import BackendError
from bt_exec.runner import ScenarioRunner
from bt_exec.scenario import load_scenario, schema
from bt_exec.tree.build import build_tree, write_dot
from bt_exec.video import FPS as VIDEO_FPS
from core.audio import read_wav
from core.cli_types import OneLineParser, int_in, name_list, path_arg, seed_arg
from core.errors import BehaviourError, BtExecError, InputError
from core.hearing import memory_reader
from core.jobs import SWITCH_INTERVAL_S
from core.language import parse_behaviour
from core.paths import writable_file, writable_folder
from core.reasons import ReasonKind
from core.world import World, type_problem
from core.yamlio import load_yaml
from planning.engines import available_engines
from planning.grounding import unknown_names
from planning.internal_sim import InternalSimulator
from planning.repair import RepairPlanner

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_CRASH = 0, 1, 2, 3


#: `bt-exec memory NAME ...` runs this module's main with the rest of the line
DELEGATED = {"generate": "memory.dataset", "train": "memory.train", "eval": "memory.evaluate"}


def main(argv: Sequence[str] | None = None) -> int:
    words = list(sys.argv[1:] if argv is None else argv)
    crash_dir: Path | None = None
    try:
        lead = 0  # the options before any command (-v, -q), which apply to every command
        while lead < len(words) and re.fullmatch(r"-v+|--verbose|-q+|--quiet-logs", words[lead]):
            lead += 1
        if words[lead:lead + 1] == ["memory"] and len(words) > lead + 1 and words[lead + 1] in DELEGATED:
            # before argparse, which cannot hand a subcommand's leading options on (REMAINDER)
            _configure_process(_verbosity(words[:lead]))
            code: int = importlib.import_module(DELEGATED[words[lead + 1]]).main(words[lead + 2:])
            return code
        args = _parser().parse_args(words)
        _configure_process(args.verbose - args.quiet_logs)
        if args.command == "run":
            crash_dir = args.out
        return int(args.run(args))
    except BtExecError as exc:
        print(f"bt-exec: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("bt-exec: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug of ours: one line here, the traceback in the run folder
        where = _write_crash(crash_dir)
        print(f"bt-exec: crash: {type(exc).__name__}: {exc}" + (f" (traceback in {where})" if where else ""),
              file=sys.stderr)
        return EXIT_CRASH


def _verbosity(options: Sequence[str]) -> int:
    """-v, -vv, --verbose count up; -q, --quiet-logs count down."""
    return sum((1 if o.startswith("-v") or o == "--verbose" else -1) * (len(o) - 1 if o.count("-") == 1 else 1)
               for o in options)


def _configure_process(verbosity: int) -> None:
    """What a library must not do to its host process, done once for the command."""
    level = logging.WARNING - 10 * verbosity
    logging.basicConfig(level=max(logging.DEBUG, min(logging.ERROR, level)),
                        format="%(levelname)s %(name)s: %(message)s")
    sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL_S))
    if os.environ.get("BT_EXEC_SHOW_LEAKS") != "1":
        atexit.register(_mute_stderr_at_exit)


def _mute_stderr_at_exit() -> None:
    """The ompl wheel's nanobind prints a reference-leak report at
    interpreter exit (a known artefact of the wheel): kept out of the
    terminal once the command has said everything it has to say."""
    try:
        sys.stderr.flush()
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
    except OSError:
        pass


def _one_torch_thread() -> None:
    """Memory queries run beside the control loop: one intra-op thread, so
    they never take both cores away from the ticks."""
    try:
        import torch  # only the memory uses it; a robot-only install may lack it
    except ImportError:
        return
    torch.set_num_threads(1)


def _import_pybullet_quietly() -> None:
    """PyBullet prints its build time on stderr the moment it is imported:
    the CLI imports it with fd 2 pointed at /dev/null for that moment."""
    sys.stderr.flush()
    saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        importlib.import_module("pybullet")
    except ImportError:
        pass  # the run reports a missing robot backend itself
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def _write_crash(folder: Path | None) -> Path | None:
    if folder is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "crash.txt"
        path.write_text(traceback.format_exc(), encoding="utf-8")
        return path
    except OSError:
        return None


def _parser() -> argparse.ArgumentParser:

    parser = OneLineParser(prog="bt-exec", description="Adaptive task executive for home-service robots.")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more diagnostics on stderr (-vv: debug)")
    parser.add_argument("-q", "--quiet-logs", action="count", default=0, help="only errors on stderr")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("repair", help="check a behaviour in a world and repair it if it cannot run")
    rep.add_argument("--world", required=True, type=Path, help="world YAML file")
    rep.add_argument("--behaviour", help="triple as words, e.g. 'milk grasp milk' (default: the file's behaviour:)")
    rep.add_argument("--engine", default="pyperplan", choices=available_engines())
    rep.add_argument("--timeout", type=float, default=2.0, help="repair time limit in seconds (default 2)")
    rep.add_argument("--json", action="store_true", help="print one JSON object")
    rep.add_argument("--dump-pddl", type=path_arg, metavar="DIR", help="write the repair problem's PDDL to DIR")
    rep.set_defaults(run=_cmd_repair)

    mem = sub.add_parser("memory", help="the episodic memory: generate data, train, evaluate, ask")
    msub = mem.add_subparsers(dest="memory_command", required=True)
    for name, text in (("generate", "write the dataset's splits"), ("train", "train a checkpoint"),
                       ("eval", "evaluate a checkpoint on every split")):
        msub.add_parser(name, help=text)  # listed for --help; main() hands these lines on (DELEGATED)
    ask = msub.add_parser("ask", help="the plan for a command (or the continuation of user behaviours)")
    ask.add_argument("command", nargs="?", default=None, help="the command; omit with --user or --audio")
    ask.add_argument("--audio", type=Path, metavar="FILE.wav",
                     help="the command spoken into a WAV file (16 kHz mono 16-bit best), instead of its text")
    ask.add_argument("--objects", required=True, type=name_list, help="comma-separated object names")
    ask.add_argument("--user", help="the user's behaviours as words, instead of a command")
    ask.add_argument("--checkpoint", type=path_arg, default=None)
    # the bound is memory.episodic.MAX_BEAM (not imported here: it would load torch for every command)
    ask.add_argument("--beam", type=int_in(1, 64), default=1, help="beam width, 1 to 64 (1: greedy, the default)")
    ask.add_argument("--json", action="store_true")
    ask.set_defaults(run=_cmd_ask)

    run = sub.add_parser("run", help="run a scenario headless; exit 0 only when every expectation holds")
    run.add_argument("scenario", type=Path, help="scenario YAML file")
    run.add_argument("--out", type=path_arg, help="write events.jsonl, report.json and tree.dot here")
    run.add_argument("--seed", type=seed_arg, default=None, help="override the scenario's seed (an integer >= 0)")
    run.add_argument("--snapshots", action="store_true", help="PNGs of the scene at each behaviour boundary (needs --out)")
    run.add_argument("--engine", default="pyperplan", choices=available_engines())
    run.add_argument("--quiet", action="store_true", help="no live log, only the summary")
    run.add_argument("--video", type=path_arg, metavar="FILE.mp4",
                     help=f"the overview camera as an MP4, {VIDEO_FPS} frames per sim second, the behaviour as a caption")
    run.add_argument("--gui", action="store_true", help="watch the live scene in PyBullet's window, in real time")
    run.set_defaults(run=_cmd_run)
    val = sub.add_parser("validate", help="check scenario files against the schema without running them")
    val.add_argument("scenarios", type=Path, nargs="+")
    val.set_defaults(run=_cmd_validate)
    sch = sub.add_parser("schema", help="print the scenario format's JSON Schema")
    sch.set_defaults(run=_cmd_schema)
    bat = sub.add_parser("batch", help="many scenario runs (seeds x layouts) on Ray, with summaries")
    bat.add_argument("scenarios", type=Path, nargs="+", help="scenario YAML files")
    bat.add_argument("--seeds", default=None, help="seeds, e.g. 0-9 or 1,4,7 (default: each file's own)")
    bat.add_argument("--layouts", type=int_in(0, 100_000), default=0,
                     help="random layouts per scenario (every object moved by up to 3 cm; default 0: as written)")
    bat.add_argument("--workers", type=int_in(1, 512), default=None, help="worker processes (default: the cores)")
    bat.add_argument("--address", default=None, help="HOST:PORT of a running Ray head node (default: start Ray here)")
    bat.add_argument("--out", type=path_arg, required=True, help="the batch folder: runs/, summary.json, .csv, .md")
    bat.add_argument("--resume", action="store_true", help="skip the runs the folder already holds finished")
    bat.set_defaults(run=_cmd_batch)
    rpt = sub.add_parser("report", help="an HTML page for a run folder (bt-exec run --out) or a batch folder")
    rpt.add_argument("folder", type=Path, help="a run's --out folder, or a batch's --out folder")
    rpt.set_defaults(run=_cmd_report)
    dot = sub.add_parser("dot", help="export the executive's behaviour tree (Graphviz dot; SVG/PNG with Graphviz)")
    dot.add_argument("--out", type=path_arg, default=None, help="file to write (default: print the dot text)")
    dot.set_defaults(run=_cmd_dot)
    return parser


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.snapshots and args.out is None:
        raise InputError("--snapshots", "", "expected --out DIR to write the snapshots to")
    if args.out is not None:
        writable_folder(args.out, "--out")  # before the run, not after it
    _one_torch_thread()
    _import_pybullet_quietly()
    echo = None if args.quiet else print
    if args.gui and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise InputError("--gui", "", "expected a display (DISPLAY is not set); run without --gui, or with --video")
    if args.video is not None:
        writable_file(args.video, "--video")  # before the run, not after it
    runner = ScenarioRunner(scenario, str(args.scenario), out=args.out, snapshots=args.snapshots, echo=echo,
                            seed=args.seed, engine=args.engine, video=args.video, gui=args.gui)
    try:
        report = runner.run(progress=not args.quiet and sys.stderr.isatty())
    finally:
        runner.close()
    for e in report.expectations:
        print(f"  {'ok  ' if e['ok'] else 'FAIL'} {e['expectation']}" + ("" if e["ok"] else f"  ({e['detail']})"))
    print(f"{scenario.name}: {'success' if report.success else 'FAILED'} in {report.sim_time_s:.1f} s sim, "
          f"{report.wall_time_s:.1f} s wall; {_counted(len(report.behaviours_executed), 'behaviour')}, "
          f"{_counted(len(report.repairs), 'repair')}, {_counted(len(report.pauses), 'pause')}"
          + (f"; outputs in {args.out}" if args.out else ""))
    return EXIT_OK if report.success else EXIT_FAILED


def _counted(n: int, what: str) -> str:
    return f"{n} {what}" if n == 1 else f"{n} {what}s"


def _cmd_validate(args: argparse.Namespace) -> int:
    """Every file given is checked; exit 2 when any is bad."""
    _import_pybullet_quietly()
    bad = 0
    for path in args.scenarios:
        unchecked, warnings = "", []
        try:
            try:
                checked = check_scenario(path)
                s, warnings = checked.scenario, checked.out_of_reach
            except BackendError as exc:  # no robot to build the scene with: the format alone
                s, unchecked = load_scenario(path), f"; layout not checked: {exc}"
        except BtExecError as exc:
            print(f"bt-exec: error: {exc}", file=sys.stderr)
            bad += 1
            continue
        counts = ", ".join(_counted(n, what) for n, what in ((len(s.world.objects), "object"),
                                                            (len(s.timeline), "event"),
                                                            (len(s.expect.end), "end expectation")))
        print(f"{path}: ok ({s.name}: {counts}{unchecked})")
        for w in warnings:
            print(f"  warning: {w}")
    return EXIT_BAD_INPUT if bad else EXIT_OK


def _cmd_batch(args: argparse.Namespace) -> int:
    from bt_exec import batch

    problems = batch.check_files(args.scenarios)
    for line in problems:
        print(f"bt-exec: error: {line}", file=sys.stderr)
    if problems:
        return EXIT_BAD_INPUT
    seeds = batch.parse_seeds(args.seeds) if args.seeds is not None else None
    runs = batch.plan(args.scenarios, seeds, args.layouts)
    writable_folder(args.out, "--out")
    summary = batch.run_batch(runs, args.out, workers=args.workers, address=args.address, resume=args.resume,
                              progress=sys.stderr.isatty())
    t = summary["totals"]
    print(f"{t['passed']}/{t['runs']} runs succeeded in {t['wall_s']:.1f} s wall ({t['workers']} workers, "
          f"start-up {t['startup_s']:.1f} s); summaries in {args.out}")
    for cls, n in t["failure_classes"].items():
        print(f"  {n} x {cls}")
    return EXIT_OK if t["passed"] == t["runs"] else EXIT_FAILED


def _cmd_report(args: argparse.Namespace) -> int:
    from bt_exec import html_report  # matplotlib and Pillow load for this command only

    batch = (args.folder / "summary.json").exists()
    page = html_report.batch_page(args.folder) if batch else html_report.run_page(args.folder)
    print(f"wrote {page}")
    return EXIT_OK


def _cmd_schema(args: argparse.Namespace) -> int:
    print(json.dumps(schema(), indent=1))
    return EXIT_OK


def _cmd_dot(args: argparse.Namespace) -> int:
    root = build_tree()
    if args.out is not None:
        writable_file(args.out, "--out")
    if args.out is None:
        print(py_trees.display.dot_tree(root).to_string())
        return EXIT_OK
    for path in write_dot(root, args.out):
        print(f"wrote {path}")
    return EXIT_OK


def _cmd_ask(args: argparse.Namespace) -> int:
    from memory.episodic import EpisodicMemory  # torch loads for the memory's commands only
    from memory.user_text import parse_user

    objects: list[str] = args.objects
    # which input to answer is said before the memory loads
    if args.audio is not None and (args.command is not None or args.user is not None):
        raise InputError("--audio", "", "expected either a spoken command (--audio) or a text command or --user, not both")
    if args.command is not None and args.user is not None:
        raise InputError("--user", "", "expected either a command or the user's behaviours (--user), not both; give one")
    if args.command is None and args.audio is None and args.user is None:
        raise InputError("command", "", "expected a command, --audio with a spoken one, or --user with the user's behaviours")
    user = parse_user(args.user, objects) if args.user is not None else None  # said before the memory loads too
    if args.audio is not None:
        read_wav(args.audio, "--audio")  # a bad file is said before the memory loads
    _one_torch_thread()
    mem = EpisodicMemory.load(args.checkpoint, beam=args.beam)
    transcript = None
    if args.audio is not None:
        transcript = _transcribe(args.audio, mem, objects)
        if not transcript:
            raise InputError(str(args.audio), "", "no words heard; expected a spoken command")
    if user is not None:
        plan = mem.from_user_behaviors(user, objects)
    else:
        plan = mem.from_command(transcript if transcript is not None else args.command, objects)
    steps = [list(b) for b in plan]
    if args.json:
        print(json.dumps(steps if transcript is None else {"transcript": transcript, "plan": steps}))
    else:
        if transcript is not None:
            print(f'heard: "{transcript}"')
        print("\n".join(str(b) for b in plan) if plan else "(empty plan)")
    return EXIT_OK


def _transcribe(path: Path, mem: Any, objects: Sequence[str]) -> str:
    """The words of a spoken command, heard with the memory's vocabulary:
    of the likeliest readings, one whose plan over `objects` most agree on."""
    from memory.speech import Recognizer  # pocketsphinx loads for spoken commands only

    text: str = Recognizer(mem.vocab.words).transcribe(path, memory_reader(mem, objects))
    return text


def _cmd_repair(args: argparse.Namespace) -> int:
    source = str(args.world)
    data = load_yaml(args.world)
    if not isinstance(data, dict):  # the world's fault, whatever --behaviour says
        raise InputError(source, "", "expected a world: a mapping with tables, robot and objects, "
                                     f"got {'an empty file' if data is None else type(data).__name__}")
    data = dict(data)
    field = data.pop("behaviour", None)
    text = args.behaviour
    if text is None:
        if not isinstance(field, str):
            raise InputError(source, "behaviour", "expected a behaviour as words (or pass --behaviour)")
        text = field
    world = World.from_dict(data, source)
    where = "--behaviour" if args.behaviour is not None else f"{source}: behaviour"
    try:
        behaviour = parse_behaviour(text)
    except BehaviourError as exc:
        raise InputError(where, "", str(exc)) from None
    missing = unknown_names(world, behaviour)
    if missing:
        raise InputError(where, "", f"'{missing[0]}' is not in the world; expected one of {', '.join(world.names)}")
    if not 0 < args.timeout <= 3600:
        raise InputError("--timeout", "", f"expected a number of seconds above 0 and at most 3600, got {args.timeout}")
    if args.dump_pddl is not None:
        writable_folder(args.dump_pddl, "--dump-pddl")
    verdict = InternalSimulator().check(world, behaviour)
    if verdict.action is None and verdict.reason is not None and verdict.reason.kind is ReasonKind.WRONG_KIND:
        # no action grounds the triple ('table grasp table'): bad input, not "no repair"
        raise InputError(where, "", f"{verdict.reason.message}; expected a behaviour of the language for these objects")
    problem = type_problem(world, behaviour)  # grounded, but of kinds its verb does not take ('pepper throw bowl')
    if problem is not None:
        raise InputError(where, "", problem)
    repair = None
    if not verdict.executable:
        planner = RepairPlanner(args.engine, timeout=args.timeout, dump_pddl=args.dump_pddl)
        repair = planner.repair(world, behaviour, verdict.reason)
    ok = verdict.executable or (repair is not None and repair.ok)
    if args.json:
        print(json.dumps(_json(verdict, repair, args.engine)))
    else:
        _print_text(source, verdict, repair)
    return EXIT_OK if ok else EXIT_FAILED


def _json(verdict: Any, repair: Any, engine: str) -> dict[str, Any]:
    out = {
        "behaviour": list(verdict.behaviour),
        "executable": verdict.executable,
        "action": str(verdict.action) if verdict.action else None,
        "reason": verdict.reason.to_dict() if verdict.reason else None,
        "repair": None, "repair_status": None, "engine": engine, "time_s": None, "valid": None,
    }
    if repair is not None:
        d = repair.to_dict()
        out |= {"repair": d["repair"], "repair_status": d["status"], "time_s": d["time_s"], "valid": d["valid"],
                "repair_reason": d["reason"], "strategy": d["strategy"], "pddl_plan": d["pddl_plan"]}
    return out


def _print_text(source: str, verdict: Any, repair: Any) -> None:
    print(f"world:      {source}")
    print(f"behaviour:  {verdict.behaviour}")
    if verdict.executable:
        print(f"internal simulator: executable as {verdict.action}")
        return
    print(f"internal simulator: not executable ({verdict.reason.kind}): {verdict.reason.message}")
    if repair.ok:
        print(f"repair:     {repair.status} by {repair.engine} in {repair.time_s * 1000:.1f} ms "
              f"({repair.strategy or 'no search'}; validator: {'valid' if repair.valid else 'INVALID'})")
        for i, b in enumerate(repair.plan, 1):
            print(f"  {i}. {b}")
        print(f"  then: {verdict.behaviour}")
    else:
        print(f"repair:     {repair.status} by {repair.engine} in {repair.time_s * 1000:.1f} ms: {repair.reason}")


if __name__ == "__main__":
    sys.exit(main())
