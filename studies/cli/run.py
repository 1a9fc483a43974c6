"""``landsight run STUDY.toml --out DIR``: run a study on dask.distributed."""

from __future__ import annotations

import argparse

from landsight.studies.cli.logs import progress_enabled


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a study config (sweep) on Dask, resumable",
                       description="Run every sample of a study TOML into --out. Finished "
                                   "samples are skipped on a rerun; failed ones are retried.")
    p.add_argument("study", help="study TOML file (see studies/configs/)")
    p.add_argument("--out", required=True, help="output folder (created; reruns resume)")
    p.add_argument("--scheduler", default=None,
                   help="address of an existing Dask scheduler, e.g. tcp://HOST:8786 "
                        "(default: a LocalCluster on this machine)")
    from landsight.studies.cli.options import THREADS_RANGE

    p.add_argument("--workers", default=None, metavar="N",
                   help=f"LocalCluster worker processes, {THREADS_RANGE.describe()} (default: "
                        "one per core)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--wait", action="store_true",
                   help="if another landsight run is writing --out, wait for it to finish "
                        "(default: exit 2 naming it)")
    p.add_argument("--replace", action="store_true",
                   help="if --out holds another landsight study (a different config hash), "
                        "delete the files it wrote first instead of refusing; refused while "
                        "another run holds --out, or when anything else is in it")
    p.set_defaults(func=_run)


def _check_scheduler(address: str) -> None:
    """A Dask address (``tcp://HOST:PORT``, ``HOST:PORT``...), checked before any work."""
    from distributed.comm.addressing import parse_address, parse_host_port

    from landsight.core.errors import InputError

    try:
        scheme, loc = parse_address(address)
        if scheme in ("tcp", "tls", "ucx"):
            parse_host_port(loc)
    except (ValueError, TypeError) as exc:
        raise InputError("--scheduler", f"not a Dask scheduler address such as "
                                        f"tcp://HOST:8786 ({exc})") from None


def _run(args: argparse.Namespace) -> int:
    from landsight.core.errors import InputError
    from landsight.studies.cli.sections import fill
    from landsight.studies.config.options import ThreadsOptions
    from landsight.studies.config.study_file import load_study
    from landsight.studies.experiment.runner import run_study

    if args.workers is not None:
        args.workers = fill(ThreadsOptions, {"workers": ("--workers", args.workers)}).workers
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    if args.variant is not None:
        from landsight.renderers.backend import KNOWN_VARIANTS

        if args.variant not in KNOWN_VARIANTS:
            raise InputError("--variant", f"must be one of {', '.join(KNOWN_VARIANTS)}, "
                                          f"got {args.variant!r}")
    study = load_study(args.study)
    summary = run_study(study, args.out, scheduler=args.scheduler, workers=args.workers,
                        progress=not args.no_progress and progress_enabled(),
                        variant=args.variant, wait=args.wait, replace=args.replace)
    from landsight.studies.cli.output import result, say

    if summary.removed_other_study:
        say(args, f"removed the other study in {args.out}")
    say(args, f"study {study.name}: {summary.total} samples, {summary.done} run, "
              f"{summary.skipped} already done, {summary.failed} failed "
              f"in {summary.seconds:.1f} s")
    for f in summary.failures:
        say(args, f"  failed {f['sample_id']}: {f['error']}")
    say(args, str(summary.out_dir))
    result(args, {"study": study.name, "out": str(summary.out_dir), "total": summary.total,
                  "done": summary.done, "skipped": summary.skipped, "failed": summary.failed,
                  "failures": [dict(f) for f in summary.failures],
                  "seconds": round(summary.seconds, 3),
                  "removed_other_study": bool(summary.removed_other_study)}, always=False)
    return 1 if summary.failed else 0
