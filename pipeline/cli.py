"""The ``knotfix`` command line (also ``python -m pipeline``).

Commands: ``build``, ``check``, ``list``, ``show``, ``diff``, ``golden``, ``slice``. A user error
prints a short message (file, line, what, fix) and exits with status 2, no traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pipeline.errors import EXIT_USER_ERROR, KnotError


def _parser() -> argparse.ArgumentParser:
    from pipeline.dag import STAGES

    stage_lines = "\n".join(f"  {s.name:<10} {s.doc}" for s in STAGES)
    p = argparse.ArgumentParser(
        prog="knotfix", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Design fixtures that tie a knot with no sensing (after W. Wang, 2016).",
        epilog=f"stages:\n{stage_lines}\n\nexit status: 0 ok, 2 bad input (the message says where and how to fix); "
               "diff: 1 when a part moved")
    p.add_argument("--knots-dir", default="knots", help="the knot library (default: knots)")
    p.add_argument("--build-dir", default="build", help="outputs and cache (default: build)")
    # The same options after the command name (knotfix build x --build-dir y) as well.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--knots-dir", default=argparse.SUPPRESS, help="the knot library (default: knots)")
    common.add_argument("--build-dir", default=argparse.SUPPRESS, help="outputs and cache (default: build)")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    b = sub.add_parser("build", parents=[common], help="design the fixtures of one or more knots into build/<name>/",
                       description="Build knots/<name>.yaml into build/<name>/ through the cached stages.")
    b.add_argument("names", nargs="+", metavar="NAME", help="knot names (knots/<name>.yaml)")
    b.add_argument("--jobs", "-j", type=_jobs, default=1, help="build this many knots in parallel (processes, ≥ 1)")
    b.add_argument("--force", action="store_true", help="recompute every stage, ignoring the cache")

    c = sub.add_parser("check", parents=[common], help="validate a knot file; print crossings, cells, units, layout",
                       description="Validate a knot file (nothing is written) and print its diagram summary, "
                                   "its rods and what the layout can fit.")
    c.add_argument("file", help="knots/<name>.yaml or a knot name")

    sub.add_parser("list", parents=[common], help="the knot library with crossing counts and fixture variants",
                   description="List knots/*.yaml with crossing counts and fixture variants.")

    s = sub.add_parser("show", parents=[common], help="print a stage's artifact as JSON",
                       description="Compute (or read from the cache) one artifact and print it as JSON.")
    s.add_argument("name", help="knot name")
    s.add_argument("stage", help="an artifact: knot, material, fixture, printer, tolerance, or a stage name")
    s.add_argument("--svg", metavar="FILE", help="also write the stage's preview drawing (diagram, rods, curve, layout, arrangement, drive) here")

    d = sub.add_parser(
        "diff", help="what changed between two STL files or two build folders (exit 1: a part moved)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Compare two STL files, or two build folders (e.g. a committed copy of build/overhand and a "
                    "fresh one).\nPer part (STL, matched by its path in the folder): volume change (mm³), bounding-"
                    "box change per axis (mm),\ntriangle-count change and the symmetric Hausdorff distance (mm) "
                    "between the surfaces. Other files are\ncompared byte for byte and listed as added, removed "
                    "or changed.",
        epilog="Hausdorff: every surface is sampled (area-weighted rows at most --spacing apart, every vertex\n"
               "included; deterministic) and each sample's distance to the other surface is exact (point-triangle).\n"
               "The printed H is the largest of these both ways: H <= true distance <= H + 1.12 x spacing, and H is\n"
               "exact when the farthest point is a vertex (moved vertices, translated faces). Identical bytes: 0.\n\n"
               "tolerance: a part is within --tol when its Hausdorff distance and each bounding-box coordinate moved\n"
               "by at most tol (mm) and its volume by at most tol x its surface area (mm3). Triangle counts are\n"
               "reported, not judged.\n\n"
               "exit status: 0 the same parts, all within tolerance (other files may differ and are listed;\n"
               "with --strict any byte change of any file gives 1); 1 a part beyond tolerance, added or removed;\n"
               "2 bad input (missing path, not a binary STL, a file against a folder)")
    d.add_argument("a", metavar="A", help="the old STL file or build folder (e.g. committed/overhand)")
    d.add_argument("b", metavar="B", help="the new one (e.g. build/overhand)")
    d.add_argument("--tol", type=float, default=1e-3, metavar="MM",
                   help="tolerance in mm (default 0.001 = 1 µm; see below)")
    d.add_argument("--spacing", type=float, default=0.5, metavar="MM",
                   help="Hausdorff sample spacing in mm (default 0.5)")
    d.add_argument("--strict", action="store_true", help="exit 1 on any byte change of any file")
    d.add_argument("--json", action="store_true", help="print the comparison as JSON instead of the table")

    sl = sub.add_parser("slice", parents=[common], help="prusa-slicer's print time and filament per plate of built knots",
                        description="Slice build/<name>/*.3mf with prusa-slicer into build/<name>/slicer-report.json "
                                    "(outside the manifest; the build needs no slicer). Exit 2 if it is missing.")
    sl.add_argument("names", nargs="+", metavar="NAME", help="built knots (build/<name>/)")

    sub.add_parser("golden", parents=[common], help="rewrite tests/golden/ from fresh builds (make golden)",
                   description="Rebuild every knot and write its output hashes to tests/golden/.")
    return p


def _jobs(text: str) -> int:
    """``--jobs``: a whole number ≥ 1 (0 or -3 are mistakes, not 1)."""
    try:
        jobs = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if jobs < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {jobs}")
    return jobs


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        _check_knots_dir(args.knots_dir)
        return {"build": cmd_build, "check": cmd_check, "list": cmd_list, "show": cmd_show,
                "diff": cmd_diff, "golden": cmd_golden, "slice": cmd_slice}[args.command](args)
    except KnotError as exc:
        print(exc.render(), file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head`: not an error
        sys.stderr.close()
        return 0
    except OSError as exc:  # the build folder or an output path: read-only, full, in the way
        from pipeline.fsutil import environment_error

        print(environment_error(exc).render(), file=sys.stderr)
        return EXIT_USER_ERROR


def _check_knots_dir(knots_dir) -> None:
    """The knot library must be a folder (a typo in --knots-dir is not an empty library)."""
    if not Path(knots_dir).is_dir():
        state = "is not a folder" if Path(knots_dir).exists() else "does not exist"
        raise KnotError(f"the knot library {knots_dir} {state}", file=str(knots_dir),
                        fix="give the folder of knot files with --knots-dir (default: knots)")


def _workspace(args):
    from pipeline.runner import Workspace

    return Workspace(".", args.knots_dir, args.build_dir)


def cmd_build(args) -> int:
    import time

    from pipeline.runner import BuildJob, executor_for

    start = time.perf_counter()
    job = BuildJob(".", args.knots_dir, args.build_dir, args.force)
    results = executor_for(min(args.jobs, len(args.names))).map(job, args.names)
    failed = internal = 0
    empty = []
    for name, error in results:
        if error:
            failed += 1
            internal += error.startswith("internal error")
            print(error, file=sys.stderr)
        else:
            out = Path(args.build_dir) / name
            printable = any(out.glob("*.3mf"))
            empty += [] if printable else [name]
            print(f"[{name}] done: {out}/" + ("" if printable else " — nothing printable (its README.md says why)"),
                  file=sys.stderr)
    nothing = f" ({len(empty)} with nothing printable: {', '.join(empty)})" if empty else ""
    print(f"{len(results) - failed} built{nothing}, {failed} failed in {time.perf_counter() - start:.2f} s",
          file=sys.stderr)
    return 1 if internal else EXIT_USER_ERROR if failed else 0


def cmd_check(args) -> int:
    from pipeline import dag
    from pipeline.loader import load_knot
    from pipeline.runner import _locate

    spec = load_knot(args.file, args.knots_dir)
    try:  # everything first, so a bad file prints nothing but the error; in memory: nothing is written
        values = dag.compute(spec, "layout", keep=("diagram", "rods"))
    except KnotError as exc:
        raise _locate(exc, spec) from None
    d, r, lay = values["diagram"], values["rods"], values["layout"]
    print(f"{spec.file}: {spec.title}")
    print(f"  strands: {len(d.strands)} ({', '.join(f'{s.id} {s.length_mm:.1f} mm' for s in d.strands)})")
    for simple in d.simplified:
        print(f"  simplified: strand {d.strands[simple.strand].id}, a dense trace: {simple.points_before} → "
              f"{simple.points_after} points, every traced point within {simple.deviation_mm:.3f} mm "
              f"(tolerance {simple.tolerance_mm:g} mm)")
    print(f"  crossings: {len(d.crossings)}  (k - s + 1 = {len(d.crossings) - len(d.strands) + 1} bounded cells "
          f"expected)")
    for c in d.crossings:
        over = d.strands[c.over_strand].id
        under = d.strands[c.under_strand].id
        print(f"    {c.label:>3}  at ({c.position[0]:8.2f}, {c.position[1]:8.2f}) mm  over {over}, under {under}, "
              f"{'right' if c.handedness > 0 else 'left'}-handed, {c.angle_deg:5.1f}°")
    print(f"  cells: {len(d.cells)}")
    for cell in d.cells:
        print(f"    C{cell.index:<3} area {cell.area_mm2:9.1f} mm²  inscribed r {cell.inscribed_radius_mm:6.2f} mm  "
              f"crossings {' '.join(map(str, cell.crossings))}")
    atomic = [u for u in d.units if u.atomic]
    print(f"  knot units: {len(d.units)} ({len(atomic)} atomic)")
    for u in d.units:
        strand = d.strands[u.strand]
        print(f"    {'atomic' if u.atomic else 'enclosing':<9} strand {strand.id}: "
              f"{strand.visits[u.first]} … {strand.visits[u.last]}  labels {' '.join(map(str, u.labels))}")
    print(f"  bridges: {len(d.bridges)}" + "".join(
        f"\n    {d.cpaths[i].start} → {d.cpaths[i].end}  {d.cpaths[i].length_mm:.1f} mm" for i in d.bridges))
    fx = spec.fixture
    print(f"  fixture: arrangement {fx.arrangement}, tightening {fx.tightening}")
    print(f"  rods: {len(r.placed)} placed, {len(r.rods)} kept, scale {r.scale:.3f} (cells need {r.min_scale:.3f})")
    bed = " × ".join(f"{x:g}" for x in spec.printer.bed_mm[:2])
    print(f"  layout: {lay.variant}" + (f", {lay.channel_mm:g} mm channel" if lay.channel_mm else "")
          + f", {lay.occlusion_elements} vertical elements forcing ≥ {lay.forced_block_length_mm:.0f} mm along the "
            f"cut axis; {'fits' if lay.fits_bed else 'does not fit'} the {bed} mm bed")
    for variant, chan, _, fits, note in lay.candidates:
        state = "taken" if (variant, chan) == (lay.variant, lay.channel_mm) else (
            "fits" if fits else "—" if fits is None else "no")
        print(f"    {variant:<10} {chan:4.1f} mm  {state:<6} {note}")
    if lay.constraints:
        print("  constraints (along the taut string, its passes stacked as they lie):")
        for a, b, target, got, err, how in lay.constraints:
            print(f"    {a} → {b}: {got:.2f} mm of {target:g} mm ({err:+.3f} %), {how}")
        print(f"    stacking: {lay.stacking}")
    later = [f"{v} {c:g} mm" if c else f"the {v} plan" for v, c, _, fits, _ in lay.candidates if fits is None]
    first = "the spool plan" if lay.variant == "spool" else f"the {lay.variant} fixture"
    print(f"  check stops after the layout: build designs {first} first"
          + (f" ({lay.channel_mm:g} mm channel)" if lay.channel_mm else "")
          + "; should its arrangement or verify turn it down, build tries "
          + (", then ".join(later) if later else "the most compact of the others") + " next")
    return 0


def cmd_list(args) -> int:
    from pipeline.loader import load_knot

    knots = sorted(p for p in Path(args.knots_dir).glob("*.yaml") if p.name != "defaults.yaml")
    print(f"{'name':<22} {'crossings':>9}  {'strands':>7}  {'arrangement':<12} {'tightening':<10} title")
    for path in knots:
        try:
            spec = load_knot(path.stem, args.knots_dir)
        except KnotError as exc:
            print(f"{path.stem:<22} {'-':>9}  {'-':>7}  invalid: {exc.what}")
            continue
        k = sum(len(s.gauss) for s in spec.strands) // 2
        print(f"{spec.name:<22} {k:>9}  {len(spec.strands):>7}  {spec.fixture.arrangement:<12} "
              f"{spec.fixture.tightening:<10} {spec.title}")
    return 0


def cmd_show(args) -> int:
    from pipeline.artifacts import to_jsonable
    from pipeline.dag import ROOTS, STAGE_BY_NAME
    from pipeline.loader import load_knot
    from pipeline.runner import roots_of, run_stages

    spec = load_knot(args.name, args.knots_dir)
    if getattr(args, "svg", None):
        _check_output_path(args.svg)
    if args.stage in ROOTS:
        values = {args.stage: roots_of(spec)[args.stage]}
    elif args.stage in STAGE_BY_NAME:
        from pipeline import previews

        # a stage's drawings may also need the artifacts upstream of it
        extra = previews.needs(args.stage) if getattr(args, "svg", None) and args.stage in previews.PREVIEWS else ()
        values = run_stages(spec, _workspace(args), args.stage, keep=(args.stage,) + extra).values
    else:
        raise KnotError(f"no artifact named {args.stage!r}",
                        fix="choose one of: " + ", ".join(ROOTS + tuple(STAGE_BY_NAME)))
    value = values[args.stage]
    if getattr(args, "svg", None):
        _write_preview(args.svg, args.stage, values, spec)
    if args.stage == "files":
        value = {rel: {"size": len(data)} for rel, data in sorted(value.items())}
    elif args.stage in ("export", "sheet"):  # their files are bytes: show each file's size
        import dataclasses

        value = dataclasses.replace(value, files=tuple((rel, {"size": len(data)}) for rel, data in value.files))
    json.dump(to_jsonable(value), sys.stdout, indent=1, sort_keys=True)
    print()
    return 0


def _write_preview(target, stage, values, spec):
    """Write ``stage``'s drawing to ``target``; a stage with more than one (layout: its
    pull and occlusion charts too) writes the others beside it, ``FILE.<name>.svg``."""
    from pipeline import previews

    if stage not in previews.PREVIEWS:
        raise KnotError(f"stage {stage!r} has no preview drawing",
                        fix="use one of: " + ", ".join(previews.PREVIEWS))
    drawn = previews.draw(stage, values, spec.title)
    if not drawn:
        raise KnotError(f"the {stage} of {spec.name} has nothing to draw", fix="see `knotfix show` without --svg")
    first, *rest = drawn.items()
    _write_output(target, first[1])
    for rel, data in rest:
        _write_output(Path(target).with_suffix(f".{Path(rel).stem}.svg"), data)


def _check_output_path(target) -> None:
    """``--svg FILE`` must name a file in an existing folder (checked before any work)."""
    path = Path(target)
    if path.is_dir():
        raise KnotError("--svg names a folder; it takes a file name", file=str(target),
                        fix=f"give a file name, e.g. --svg {path / 'preview.svg'}")
    if not path.parent.is_dir():
        state = "is not a folder" if path.parent.exists() else "does not exist"
        raise KnotError(f"the folder {path.parent} {state}", file=str(target),
                        fix="create the folder first, or write the drawing somewhere that exists")


def _write_output(target, data: bytes) -> None:
    try:
        Path(target).write_bytes(data)
    except OSError as exc:
        raise KnotError(f"cannot write the drawing: {exc.strerror}", file=str(target),
                        fix="choose a file you may write, in a folder that exists") from None


def cmd_diff(args) -> int:
    from pipeline.diff import diff_paths, format_report, report_json

    report = diff_paths(args.a, args.b, tol=args.tol, spacing=args.spacing, strict=args.strict)
    if args.json:
        json.dump(report_json(report), sys.stdout, indent=1, sort_keys=True, ensure_ascii=False)
        print()
    else:
        sys.stdout.write(format_report(report))
    return report.exit_code


def cmd_slice(args) -> int:
    from pipeline.slicer import main as slice_main

    return slice_main(list(args.names) + ["--build-dir", args.build_dir, "--knots-dir", args.knots_dir])


def cmd_golden(args) -> int:
    from pipeline.golden import write_golden

    for line in write_golden(_workspace(args), Path("tests/golden")):
        print(line, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
