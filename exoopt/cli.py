"""Command line: ``exoopt rom``, ``exoopt grid`` and ``exoopt samples`` (cable commands: :mod:`exoopt.cli_cable`).

Degrees at the surface, radians inside. Bad input ends with one line on stderr
naming the value, exit status 2, and no output file written.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

import numpy as np

from exoopt.arguments import Parser, check_output_path, parse_floats, parse_int
from exoopt.cli_cable import add_cable_parsers, cmd_cable, cmd_tensions
from exoopt.csvfiles import InputError, read_quaternions, read_table, write_csv
from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import PARAMETER_NAMES, Design
from exoopt.fileio import dumps_json
from exoopt.human.rom import HumerusTorsoModel, ShoulderLimits

#: Seed 000's best design (Table 3, mode 2, eps 0): the default of ``exoopt rom``.
DEFAULT_DESIGN = "71.5,32.3,63.8,71.1,-25.7"


def _design(text: str) -> Design:
    parts = [p.strip() for p in text.split(",")]
    try:
        return Design.from_degrees(parts)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _mode(text: str) -> int:
    if text.strip() not in ("1", "2"):
        raise InputError(f"mode {text!r} must be 1 or 2")
    return int(text)


def _eps(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"eps {text!r} is not a number") from None
    if not math.isfinite(v) or v < 0.0:
        raise InputError(f"eps {text!r} must be a finite number >= 0")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="exoopt", description="Optimal design of wearable shoulder robots.")
    sub = p.add_subparsers(dest="command", parser_class=Parser)

    r = sub.add_parser("rom", help="range of motion of a 3R exoskeleton design (seed 000)")
    r.add_argument("--design", default=DEFAULT_DESIGN, help="a0x,a0y,a1,a2,a3 in degrees (Table 2 order)")
    r.add_argument("--mode", default="2", help="IK mode: 1 (theta2 in (0,180)) or 2 (theta2 in (-180,0))")
    r.add_argument("--eps", default="0", help="singularity threshold on sigma_min(J)")
    r.add_argument("--task", default="full", help="full, A, B (design notes §3) or custom with --azimuth/--elevation")
    r.add_argument("--azimuth", help="custom task: elbow azimuth range LO,HI (deg, from lateral towards anterior)")
    r.add_argument("--elevation", help="custom task: elbow elevation range LO,HI (deg)")
    r.add_argument("--task-file", help="custom task: CSV w,x,y,z of recorded orientations")
    r.add_argument(
        "--task-radius", default="10", help="with --task-file: radius around each recorded orientation (deg)"
    )
    r.add_argument("--samples", help="CSV w,x,y,z of R_H in the torso frame, replacing the built-in set")
    r.add_argument("--designs", help="CSV a0x,a0y,a1,a2,a3 (deg): evaluate every row")
    r.add_argument("--sampler", default="repulsion", help="built-in set: repulsion, super-fibonacci or random")
    r.add_argument("--n-samples", default="30000", help="size of the built-in set")
    r.add_argument("--seed", default="0", help="seed of the built-in set")
    r.add_argument("--no-collision", action="store_true", help="switch the exoskeleton-wearer collision check off")
    r.add_argument(
        "--no-human-torso", action="store_true", help="switch the humerus-torso check of the human model off"
    )
    r.add_argument("--arm-radius", help="upper-arm cap radius (deg)")
    r.add_argument("--torso-a", help="torso arc end a, x,y,z in the torso frame")
    r.add_argument("--torso-b", help="torso arc end b, x,y,z in the torso frame")
    r.add_argument("--torso-radius", help="torso band half-width (deg)")
    r.add_argument("--limits", help="eq. (1) constants phi_Am,phi_AM,phi_Fm,phi_FM,phi_Rm,phi_RM (deg)")
    r.add_argument("--per-sample", help="write one CSV row per input sample here")
    r.add_argument("--plot", help="draw the ROM map to this PNG")
    r.add_argument("--json", action="store_true", help="print JSON")
    r.add_argument("--problem", help="TOML problem file giving defaults for these options (see problems/)")

    s = sub.add_parser("samples", help="build a rotation set and report its quality")
    s.add_argument("--method", default="repulsion", help="repulsion, super-fibonacci or random")
    s.add_argument("--n", default="30000")
    s.add_argument("--seed", default="0")
    s.add_argument("--out", help="write the set as CSV w,x,y,z")
    s.add_argument("--json", action="store_true")
    g = sub.add_parser("grid", help="exhaustive search over a grid of designs (seed 000 §4.1)")
    g.add_argument("--step", default="10", help="grid step (deg); each parameter from its lower bound up to its upper")
    g.add_argument("--mode", default="2")
    g.add_argument("--eps", default="0")
    g.add_argument("--task", default="full", help="full, A, B or custom with --azimuth/--elevation")
    g.add_argument("--azimuth", help="custom task: elbow azimuth range LO,HI (deg)")
    g.add_argument("--elevation", help="custom task: elbow elevation range LO,HI (deg)")
    g.add_argument("--task-file", help="custom task: CSV w,x,y,z of recorded orientations")
    g.add_argument("--task-radius", default="10")
    g.add_argument("--no-collision", action="store_true")
    g.add_argument("--arm-radius")
    g.add_argument("--torso-a")
    g.add_argument("--torso-b")
    g.add_argument("--torso-radius")
    g.add_argument("--top", default="10", help="how many of the best designs to report")
    g.add_argument("--out", help="write every design's ROM as CSV a0x,a0y,a1,a2,a3,rom_percent")
    g.add_argument("--json", action="store_true")
    g.add_argument("--problem", help="TOML problem file giving defaults for these options")
    add_cable_parsers(sub)
    return p


def _collision(a: argparse.Namespace) -> CollisionModel:
    base = CollisionModel()
    kw: dict[str, object] = {}
    if a.arm_radius is not None:
        kw["arm_radius_deg"] = parse_floats(a.arm_radius, 1, "--arm-radius")[0]
    if a.torso_radius is not None:
        kw["torso_radius_deg"] = parse_floats(a.torso_radius, 1, "--torso-radius")[0]
    if a.torso_a is not None:
        kw["torso_a"] = tuple(parse_floats(a.torso_a, 3, "--torso-a"))
    if a.torso_b is not None:
        kw["torso_b"] = tuple(parse_floats(a.torso_b, 3, "--torso-b"))
    try:
        return CollisionModel(
            arm_radius_deg=kw.get("arm_radius_deg", base.arm_radius_deg),  # type: ignore[arg-type]
            torso_a=kw.get("torso_a", base.torso_a),  # type: ignore[arg-type]
            torso_b=kw.get("torso_b", base.torso_b),  # type: ignore[arg-type]
            torso_radius_deg=kw.get("torso_radius_deg", base.torso_radius_deg),  # type: ignore[arg-type]
            enabled=not a.no_collision,
        )
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _task(a: argparse.Namespace):
    from exoopt.tasks import TASKS, DirectionRegion, RecordedRegion

    if a.task_file is not None:
        radius = parse_floats(a.task_radius, 1, "--task-radius")[0]
        if not 0.0 < radius <= 180.0:
            raise InputError(f"--task-radius {radius:g} must be in (0, 180] degrees")
        q = read_quaternions(a.task_file, "task")
        return RecordedRegion("file", q / np.linalg.norm(q, axis=1, keepdims=True), radius)
    if a.azimuth is not None or a.elevation is not None:
        az = tuple(parse_floats(a.azimuth, 2, "--azimuth")) if a.azimuth else (-180.0, 180.0)
        el = tuple(parse_floats(a.elevation, 2, "--elevation")) if a.elevation else (-90.0, 90.0)
        try:
            return DirectionRegion("custom", az, el)  # type: ignore[arg-type]
        except ValueError as exc:
            raise InputError(str(exc)) from None
    if a.task not in TASKS:
        raise InputError(f"task {a.task!r} must be one of full, A, B (or give --azimuth/--elevation/--task-file)")
    return TASKS[a.task]


def _limits(a: argparse.Namespace) -> ShoulderLimits:
    if a.limits is None:
        return ShoulderLimits()
    v = parse_floats(a.limits, 6, "--limits")
    try:
        return ShoulderLimits(*v)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _note(message: str) -> None:
    print(f"exoopt: {message}", file=sys.stderr, flush=True)


def _progress(done: int, total: int) -> None:
    print(f"exoopt: evaluated {done}/{total} designs", file=sys.stderr, flush=True)


def cmd_rom(a: argparse.Namespace) -> int:
    from exoopt.evaluate import SampleSet, evaluate, evaluate_many, per_sample
    from exoopt.sampling.so3 import METHODS, rotation_set

    mode = _mode(a.mode)
    eps = _eps(a.eps)
    design = _design(a.design)
    collision = _collision(a)
    limits = _limits(a)
    task = _task(a)
    torso = HumerusTorsoModel(enabled=not a.no_human_torso)
    designs = None
    if a.designs is not None:
        rows = read_table(a.designs, PARAMETER_NAMES, "designs")
        designs = []
        for i, row in enumerate(rows):
            try:
                designs.append(Design.from_degrees(row))
            except ValueError as exc:
                raise InputError(f"designs file {a.designs!r} line {i + 2}: {exc}") from None
        if a.per_sample or a.plot:
            raise InputError("--per-sample and --plot take one --design, not a --designs file")
    check_output_path(a.per_sample, "--per-sample")
    check_output_path(a.plot, "--plot")
    if a.plot is not None and not a.plot.lower().endswith(".png"):
        raise InputError(f"--plot {a.plot!r} must name a .png file")
    if a.samples is not None:
        samples = SampleSet.from_quaternions(read_quaternions(a.samples), task, limits, torso)
    else:
        if a.sampler not in METHODS:
            raise InputError(f"sampler {a.sampler!r} must be one of {', '.join(METHODS)}")
        n = parse_int(a.n_samples, "--n-samples", 2)
        seed = parse_int(a.seed, "--seed", 0)
        q = rotation_set(a.sampler, n, seed, progress=_note).quaternions
        samples = SampleSet.from_quaternions(q, task, limits, torso)

    if designs is not None:
        results = []
        chunk = 5000
        for i in range(0, len(designs), chunk):
            results += evaluate_many(designs[i : i + chunk], samples, mode, eps, collision)
            if len(designs) > chunk:
                _progress(min(i + chunk, len(designs)), len(designs))
        if a.json:
            print(dumps_json([r.to_dict() for r in results]))
        else:
            print("a0x,a0y,a1,a2,a3,rom_percent,n_reached,n_unreachable,n_collision,n_singular")
            for r in results:
                d = r.design_deg
                print(
                    ",".join(f"{d[k]:g}" for k in PARAMETER_NAMES) + f",{r.rom_percent:.2f},{r.n_reached},"
                    f"{r.n_unreachable},{r.n_collision},{r.n_singular}"
                )
        return 0

    res = evaluate(design, samples, mode, eps, collision, per_constraint=True)
    if a.per_sample is not None or a.plot is not None:
        ps = per_sample(design, samples, mode, eps, collision)
        if a.per_sample is not None:
            header = ["human_feasible", "reachable", "collision_free", "nonsingular", "reached", "sigma_min"]
            cols = [ps.human_feasible, ps.reachable, ps.collision_free, ps.nonsingular, ps.reached]
            if task.name != "full":
                header.append("in_task")
                cols.append(ps.in_task)
            ints = np.stack(cols, 1).astype(int)
            rows = [[*map(int, r[:5]), f"{s:.12g}", *map(int, r[5:])] for r, s in zip(ints, ps.sigma_min, strict=True)]
            write_csv(a.per_sample, header, rows)
        if a.plot is not None:
            from exoopt.plotting import plot_rom_map

            plot_rom_map(samples, ps, res, a.plot)
    if a.json:
        print(dumps_json(res.to_dict()))
    else:
        print(
            f"ROM {res.rom_percent:.2f} % of the human range ({res.n_reached} of {res.n_human} human-feasible samples, "
            f"task {res.task}); unreachable {res.n_unreachable}, colliding {res.n_collision}, "
            f"singular {res.n_singular}; "
            f"design {','.join(f'{v:g}' for v in design.degrees())} deg, mode {mode}, eps {eps:g}"
        )
    return 0


def cmd_grid(a: argparse.Namespace) -> int:
    import time

    from exoopt.evaluate import SampleSet, rom_of_designs
    from exoopt.exo.design import design_grid

    mode = _mode(a.mode)
    eps = _eps(a.eps)
    step = parse_floats(a.step, 1, "--step")[0]
    if not 1.0 <= step <= 180.0:
        raise InputError(f"--step {step:g} must be between 1 and 180 degrees")
    top = parse_int(a.top, "--top", 1)
    collision = _collision(a)
    task = _task(a)
    check_output_path(a.out, "--out")
    samples = SampleSet.from_quaternions(rotation_set_for_cli(), task)
    G = design_grid(step)
    rom = np.empty(len(G))
    chunk = 20_000
    t0 = time.time()
    for i in range(0, len(G), chunk):
        rom[i : i + chunk] = rom_of_designs(np.radians(G[i : i + chunk]), samples, mode, eps, collision)
        _note(f"grid: {min(i + chunk, len(G)):,}/{len(G):,} designs, {time.time() - t0:.0f} s")
    order = np.argsort(-rom, kind="stable")[:top]
    if a.out is not None:
        write_csv(
            a.out,
            [*PARAMETER_NAMES, "rom_percent"],
            [[*(f"{v:g}" for v in d), f"{r:.4f}"] for d, r in zip(G, rom, strict=True)],
        )
    best = [
        {"design": dict(zip(PARAMETER_NAMES, map(float, G[i]), strict=True)), "rom_percent": float(rom[i])}
        for i in order
    ]
    out = {
        "n_designs": len(G),
        "step_deg": step,
        "mode": mode,
        "eps": eps,
        "task": task.name,
        "n_human": samples.n_human,
        "best": best,
        "collision": collision.to_dict(),
    }
    if a.json:
        print(dumps_json(out))
    else:
        print(f"{len(G):,} designs, mode {mode}, eps {eps:g}, task {task.name}; best:")
        for i in order:
            print("  " + ",".join(f"{v:g}" for v in G[i]) + f"  ROM {rom[i]:.2f} %")
    return 0


def rotation_set_for_cli() -> np.ndarray:
    """The built-in 30,000-rotation set, announcing a first build on stderr."""
    from exoopt.sampling.so3 import rotation_set

    return rotation_set(progress=_note).quaternions


def cmd_samples(a: argparse.Namespace) -> int:
    from exoopt.evaluate import SampleSet
    from exoopt.sampling.so3 import METHODS, RotationSet, rotation_set

    if a.method not in METHODS:
        raise InputError(f"method {a.method!r} must be one of {', '.join(METHODS)}")
    n = parse_int(a.n, "--n", 2)
    seed = parse_int(a.seed, "--seed", 0)
    check_output_path(a.out, "--out")
    rs: RotationSet = rotation_set(a.method, n, seed, progress=_note)
    ss = SampleSet.from_quaternions(rs.quaternions)
    info = {
        "method": a.method,
        "n": rs.n,
        "seed": seed,
        "mean_nearest_neighbour_deg": rs.mean_nearest_neighbour_angle_deg(),
        "covering_radius_deg": rs.covering_radius_deg(),
        "n_human": ss.n_human,
        "n_human_outside_limits": ss.human.n_outside_limits,
        "n_human_torso_collision": ss.human.n_torso_collision,
    }
    if a.out:
        write_csv(a.out, ["w", "x", "y", "z"], [[f"{v:.17g}" for v in q] for q in rs.quaternions])
    if a.json:
        print(dumps_json(info))
    else:
        print(
            f"{info['n']} rotations ({a.method}): "
            f"mean nearest-neighbour angle {info['mean_nearest_neighbour_deg']:.2f} deg, "
            f"covering radius ~{info['covering_radius_deg']:.2f} deg; human-feasible {info['n_human']} "
            f"({100.0 * info['n_human'] / info['n']:.2f} %), humerus-torso removed {info['n_human_torso_collision']}"
        )
    return 0


def apply_problem(parser: argparse.ArgumentParser, args_list: list[str], path: str) -> argparse.Namespace:
    """Re-parse ``args_list`` with the options of a TOML problem file as defaults.

    Keys are option names with ``-`` or ``_`` (``design``, ``mode``, ``eps``, ``task``,
    ``no-collision``, ``arm-radius``, ...); lists become comma-separated values. Options
    given on the command line win over the file.
    """
    import tomllib

    try:
        with open(path, "rb") as fh:
            spec = tomllib.load(fh)
    except OSError as exc:
        raise InputError(f"cannot read problem file {path!r}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"problem file {path!r} is not valid TOML: {exc}") from None
    command = args_list[0]
    sub = next(a for a in parser._subparsers._group_actions if isinstance(a, argparse._SubParsersAction))  # type: ignore[union-attr]
    subparser = sub.choices[command]
    known = {act.dest for act in subparser._actions}
    defaults: dict[str, object] = {}
    for key, value in spec.items():
        if key == "description":
            continue
        dest = key.replace("-", "_")
        if dest not in known or dest == "problem":
            raise InputError(f"problem file {path!r}: unknown option {key!r} for exoopt {command}")
        if isinstance(value, bool):
            defaults[dest] = value
        elif isinstance(value, list):
            defaults[dest] = ",".join(str(v) for v in value)
        else:
            defaults[dest] = str(value)
    subparser.set_defaults(**defaults)
    return parser.parse_args(args_list)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 on bad input)."""
    parser = build_parser()
    args_list = list(sys.argv[1:] if argv is None else argv)
    try:
        if not args_list:
            args_list = ["rom"]
        a = parser.parse_args(args_list)
        if getattr(a, "problem", None):
            a = apply_problem(parser, args_list, a.problem)
        if a.command == "rom":
            return cmd_rom(a)
        if a.command == "samples":
            return cmd_samples(a)
        if a.command == "grid":
            return cmd_grid(a)
        if a.command == "cable":
            return cmd_cable(a)
        if a.command == "tensions":
            return cmd_tensions(a)
        parser.print_help()
        return 2
    except InputError as exc:
        print(f"exoopt: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):
            return 1
        where = f" {exc.filename!r}" if exc.filename else ""
        print(f"exoopt: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
