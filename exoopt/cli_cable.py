"""Command line of the cable-driven rehabilitator: ``exoopt cable`` and ``exoopt tensions``.

Lengths in mm, angles in degrees, moments in N m, tensions in N at the surface.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from exoopt.arguments import check_output_path, parse_floats, parse_int
from exoopt.csvfiles import InputError, read_table, write_csv
from exoopt.fileio import dumps_json


def add_cable_parsers(sub: Any) -> None:
    """Add the ``cable`` and ``tensions`` sub-commands."""
    for name, help_ in (
        ("cable", "force closure, stiffness, WMI and GSCI of a cable-driven shoulder mechanism (seed 001)"),
        ("tensions", "minimal cable tensions per pose under a load (seed 001)"),
    ):
        c = sub.add_parser(name, help=help_)
        c.add_argument("--layout", default="3-3", help="3-3, N-N (N >= 4) or a JSON file of points and cables")
        c.add_argument("--r1", default="200", help="base ring radius (mm)")
        c.add_argument("--r2", default="100", help="platform ring radius (mm)")
        c.add_argument("--d1", default="100", help="base ring offset below the shoulder along -z (mm)")
        c.add_argument("--d2", default="200", help="platform ring offset along the humerus (mm)")
        c.add_argument("--twist", help="N-N layouts: platform ring twist (deg), default 180/N")
        c.add_argument("--poses", help="CSV phi,theta,sigma (deg, tilt-and-torsion)")
        c.add_argument("--per-pose", help="write one CSV row per pose here")
        c.add_argument("--json", action="store_true", help="print JSON")
        c.add_argument("--problem", help="TOML problem file giving defaults for these options (see problems/)")
        if name == "cable":
            c.add_argument("--n", default="25", help="partition resolution (4 n^3 elements)")
            c.add_argument("--theta-max", default="140", help="workspace limit on tilt theta (deg)")
            c.add_argument("--profile", help="CSV phi,theta_max (deg): irregular workspace boundary")
            c.add_argument("--plot", help="draw the cylindrical workspace plot to this PNG")
            c.add_argument("--arm-mass", help="also report the wrench-feasible workspace under the arm's weight (kg)")
            c.add_argument("--arm-com", default="150", help="with --arm-mass: centre of mass along the humerus (mm)")
            c.add_argument("--tmin", default="0", help="with --arm-mass: lower tension bound (N)")
            c.add_argument("--tmax", default="1000", help="with --arm-mass: upper tension bound (N)")
            c.add_argument(
                "--tension-stiffness",
                action="store_true",
                help="SCI with the tension-induced term that eq. (3) drops (tensions within --tmin/--tmax)",
            )
            c.add_argument(
                "--k-prime", default="10000", help="cables' axial stiffness k' (N), with --tension-stiffness"
            )
        else:
            c.add_argument("--moment", help="external moment MX,MY,MZ about the shoulder (N m, base frame)")
            c.add_argument("--arm-mass", help="arm mass (kg); gravity along -y of the base frame")
            c.add_argument("--arm-com", help="centre of mass distance along the humerus (mm)")
            c.add_argument("--tmin", default="0", help="lower tension bound (N)")
            c.add_argument("--tmax", default="1000", help="upper tension bound (N)")
            c.add_argument("--norm", default="1", help="1: minimise sum T (LP); 2: minimise |T|_2 (QP)")
            c.add_argument(
                "--solver", default="fast", help="fast (exact enumeration; clarabel beyond 10 cables) or clarabel"
            )


def _layout(a: argparse.Namespace):
    from exoopt.cable.layout import CableLayout, build_layout

    if a.layout.lower().endswith(".json"):
        try:
            with open(a.layout, encoding="utf-8") as fh:
                spec = json.load(fh)
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read layout file {a.layout!r}: {exc}") from None
        try:
            return CableLayout(np.array(spec["base"], float), np.array(spec["platform"], float), spec["cables"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"layout file {a.layout!r}: {exc}") from None
    dims = {k: parse_floats(getattr(a, k), 1, f"--{k}")[0] for k in ("r1", "r2", "d1", "d2")}
    for k in ("r1", "r2"):
        if dims[k] <= 0:
            raise InputError(f"radius --{k}={dims[k]:g} mm must be positive")
    name = a.layout
    parts = name.split("-")
    if len(parts) == 2 and parts[0] == parts[1] and parts[0].isdigit() and name != "3-3":
        n = int(parts[0])
        if n < 4:
            raise InputError(
                f"layout {name!r} has {n} cables: three rotational freedoms cannot be force-closed by fewer than four"
            )
        twist = parse_floats(a.twist, 1, "--twist")[0] if a.twist is not None else None
        from exoopt.cable.layout import layout_n_n

        return layout_n_n(n, dims["r1"], dims["r2"], dims["d1"], dims["d2"], twist)
    try:
        return build_layout(name, dims["r1"], dims["r2"], dims["d1"], dims["d2"])
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _arm(a: argparse.Namespace) -> tuple[float, float]:
    """``(mass_kg, com_mm)`` from ``--arm-mass`` and ``--arm-com``, both non-negative."""
    mass = parse_floats(a.arm_mass, 1, "--arm-mass")[0]
    com = parse_floats(a.arm_com, 1, "--arm-com")[0]
    if mass < 0:
        raise InputError(f"--arm-mass {mass:g} kg must not be negative")
    if com < 0:
        raise InputError(f"--arm-com {com:g} mm must not be negative")
    return mass, com


def _poses(path: str) -> np.ndarray:
    return np.radians(read_table(path, ("phi", "theta", "sigma"), "poses"))


def cmd_cable(a: argparse.Namespace) -> int:
    from exoopt.cable.kernels import fc_sci_batch
    from exoopt.cable.workspace import WorkspaceLimits, evaluate_workspace

    layout = _layout(a)
    n = parse_int(a.n, "--n", 1)
    if n > 80:
        raise InputError(f"--n {n} is too fine (4 n^3 = {4 * n**3} poses); use at most 80")
    tmax = parse_floats(a.theta_max, 1, "--theta-max")[0]
    if not 0.0 < tmax <= 180.0:
        raise InputError(f"--theta-max {tmax:g} must be in (0, 180] degrees")
    profile = None
    if a.profile is not None:
        prof = read_table(a.profile, ("phi", "theta_max"), "profile")
        profile = (tuple(prof[:, 0]), tuple(prof[:, 1]))
    check_output_path(a.per_pose, "--per-pose")
    check_output_path(a.plot, "--plot")
    if a.plot is not None and not a.plot.lower().endswith(".png"):
        raise InputError(f"--plot {a.plot!r} must name a .png file")
    poses = _poses(a.poses) if a.poses is not None else None
    limits = WorkspaceLimits(theta_max_deg=tmax, theta_max_profile=profile)
    load_kw: dict[str, Any] = {}
    if a.arm_mass is not None or a.tension_stiffness:
        lo = parse_floats(a.tmin, 1, "--tmin")[0]
        hi = parse_floats(a.tmax, 1, "--tmax")[0]
        if lo > hi:
            raise InputError(f"--tmin {lo:g} N exceeds --tmax {hi:g} N")
        load_kw.update(t_min=lo, t_max=hi)
    if a.tension_stiffness:
        kp = parse_floats(a.k_prime, 1, "--k-prime")[0]
        if kp <= 0:
            raise InputError(f"--k-prime {kp:g} N must be positive")
        if load_kw["t_max"] <= 0:
            raise InputError(f"--tmax {load_kw['t_max']:g} N must be positive with --tension-stiffness")
        load_kw.update(tension_stiffness=True, k_prime=kp)
    if a.arm_mass is not None:
        from exoopt.cable.workspace import arm_load

        load_kw["load"] = arm_load(*_arm(a))
    res = evaluate_workspace(layout, n, limits, **load_kw)
    if poses is not None:
        P, B = layout.cable_platform_points(), layout.cable_base_points()
        phi, theta, sigma = (np.ascontiguousarray(poses[:, i]) for i in range(3))
        fc, sci = fc_sci_batch(phi, theta, sigma, P, B)
        if a.tension_stiffness and np.any(fc):
            from exoopt.cable.pose import tilt_torsion_matrix
            from exoopt.cable.workspace import tension_sci

            i = np.flatnonzero(fc)
            Rp = tilt_torsion_matrix(phi[i], theta[i], sigma[i])
            full, ok = tension_sci(
                Rp, layout, load_kw.get("load"), load_kw["t_min"], load_kw["t_max"], load_kw["k_prime"]
            )
            sci[i[ok]] = full[ok]
        table = np.degrees(poses)
    else:
        ws = res.in_workspace
        fc, sci = res.force_closure[ws], res.sci[ws]
        part = res.partition
        table = np.degrees(np.stack([part.phi[ws], part.theta[ws], part.sigma[ws]], 1))
    if a.per_pose is not None:
        rows = [
            [f"{r[0]:.10g}", f"{r[1]:.10g}", f"{r[2]:.10g}", int(f), f"{s:.10g}"]
            for r, f, s in zip(table, fc, sci, strict=True)
        ]
        write_csv(a.per_pose, ["phi", "theta", "sigma", "force_closure", "sci"], rows)
    if a.plot is not None:
        from exoopt.plotting import plot_cable_workspace

        plot_cable_workspace(res, a.plot, title=f"{layout.name} layout")
    out = {
        "wmi": res.wmi,
        "gsci": res.gsci,
        "n": n,
        "n_poses": len(fc),
        "n_force_closure": int(np.count_nonzero(fc)),
        "layout": layout.name,
        "cables": layout.to_json(),
    }
    if res.wfi is not None:
        out["wfi"] = res.wfi
    if a.json:
        print(dumps_json(out))
    else:
        print(
            f"WMI {res.wmi:.3f}, GSCI {res.gsci:.3f} ({layout.name}, {layout.m} cables, n = {n}); "
            f"force closure at {out['n_force_closure']} of {out['n_poses']} poses"
        )
    return 0


def cmd_tensions(a: argparse.Namespace) -> int:
    from exoopt.cable.pose import tilt_torsion_matrix
    from exoopt.cable.statics import arm_moment, structure_matrix
    from exoopt.cable.tensions import minimal_tensions

    layout = _layout(a)
    if a.poses is None:
        raise InputError("tensions needs --poses FILE (CSV phi,theta,sigma in degrees)")
    t_min = parse_floats(a.tmin, 1, "--tmin")[0]
    t_max = parse_floats(a.tmax, 1, "--tmax")[0]
    if t_min > t_max:
        raise InputError(f"--tmin {t_min:g} N exceeds --tmax {t_max:g} N")
    if a.norm not in ("1", "2"):
        raise InputError(f"--norm {a.norm!r} must be 1 or 2")
    norm = int(a.norm)
    if a.solver not in ("fast", "clarabel"):
        raise InputError(f"--solver {a.solver!r} must be fast or clarabel")
    if a.moment is not None and (a.arm_mass is not None or a.arm_com is not None):
        raise InputError("give either --moment or --arm-mass with --arm-com, not both")
    if a.moment is None and (a.arm_mass is None or a.arm_com is None):
        raise InputError("give --moment MX,MY,MZ or both --arm-mass KG and --arm-com MM")
    check_output_path(a.per_pose, "--per-pose")
    poses = _poses(a.poses)
    R = tilt_torsion_matrix(poses[:, 0], poses[:, 1], poses[:, 2])
    if a.moment is not None:
        w = np.broadcast_to(np.array(parse_floats(a.moment, 3, "--moment")), (len(R), 3)).copy()
    else:
        w = arm_moment(R, *_arm(a))
    A, _ = structure_matrix(R, layout)
    feas, T = minimal_tensions(A, w, t_min, t_max, norm, "auto" if a.solver == "fast" else "clarabel")
    if a.per_pose is not None:
        header = ["feasible", "total"] + [f"t{i + 1}" for i in range(layout.m)]
        rows = []
        for f, t in zip(feas, T, strict=True):
            rows.append([int(f), f"{np.sum(t):.10g}" if f else "nan", *(f"{v:.10g}" if f else "nan" for v in t)])
        write_csv(a.per_pose, header, rows)
    out = {
        "n_poses": len(R),
        "n_feasible": int(np.count_nonzero(feas)),
        "norm": norm,
        "t_min": t_min,
        "t_max": t_max,
        "layout": layout.name,
        "cables": layout.to_json(),
    }
    if a.json:
        print(dumps_json(out))
    else:
        tot = np.sum(T[feas], axis=1)
        extra = f"; total tension {tot.min():.1f}-{tot.max():.1f} N" if tot.size else ""
        print(f"minimal tensions exist at {out['n_feasible']} of {out['n_poses']} poses{extra}")
    return 0


__all__ = ["add_cable_parsers", "cmd_cable", "cmd_tensions"]
