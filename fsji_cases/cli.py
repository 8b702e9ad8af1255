"""Command-line entry point: ``fsji reproduce <study> [--quick] [--out DIR] ...``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from fsji_cases.studies import available_studies, load_study


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fsji",
        description="Reproduce the tables and figures of the FSJI dissertation with romkit.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    rep = sub.add_parser("reproduce", help="run one or more studies and write tables and figures")
    rep.add_argument(
        "studies",
        nargs="*",
        metavar="study",
        help=f"studies to run (default: all available: {', '.join(available_studies())})",
    )
    rep.add_argument("--quick", action="store_true", help="same code path on less data (minutes)")
    rep.add_argument(
        "--rerun",
        action="store_true",
        help="cfd study: run the OpenFOAM cases instead of drawing the shipped results",
    )
    rep.add_argument("--out", default="results", type=Path, help="output folder (default: results)")
    rep.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: serial)"
    )
    rep.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="Dask distributed scheduler address, e.g. tcp://127.0.0.1:8786 (needs the dask extra)",
    )

    sub.add_parser("list", help="list the available studies")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``fsji`` command; returns the process exit code."""
    parser = _build_parser()
    args = parser.parse_args(argv)

    if args.command == "list":
        for name in available_studies():
            print(f"{name:12s} {load_study(name).DESCRIPTION}")
        return 0

    from fsji_cases.cfd._foam import FoamNotFoundError
    from romkit.utils import make_executor

    names = args.studies or available_studies()
    try:
        modules = [(name, load_study(name)) for name in names]
    except ValueError as exc:
        parser.error(str(exc))
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers must be a positive integer; got {args.workers}.")

    executor = make_executor(args.workers, args.scheduler)
    try:
        for name, module in modules:
            out_dir = Path(args.out) / name
            out_dir.mkdir(parents=True, exist_ok=True)
            t0 = time.perf_counter()
            print(f"[fsji] {name}: {module.DESCRIPTION}", flush=True)
            extra = {"rerun": True} if args.rerun and name == "cfd" else {}
            try:
                tables = module.run(out_dir, quick=args.quick, executor=executor, **extra)
            except FoamNotFoundError as exc:
                print(f"[fsji] {name}: {exc}", file=sys.stderr, flush=True)
                return 2
            dt = time.perf_counter() - t0
            print(
                f"[fsji] {name}: {len(tables)} table(s) written to {out_dir} in {dt:.1f} s",
                flush=True,
            )
    finally:
        executor.shutdown(wait=True)
        client = getattr(executor, "_romkit_client", None)
        if client is not None:
            client.close()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
