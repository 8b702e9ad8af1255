"""Command-line entry point: ``fsji reproduce <study> [--quick] [--out DIR] ...``."""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from fsji_cases.studies import available_studies, load_study

#: Exit code of a run stopped by Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130


def _version() -> str:
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("fsji-romkit")
    except PackageNotFoundError:  # running from a source tree
        from fsji_cases import __version__

        return __version__


def _run_times() -> str:
    lines = ["expected run time on one core (quick / full):"]
    for name in available_studies():
        module = load_study(name)
        quick, full = getattr(module, "RUN_TIME", ("?", "?"))
        lines.append(f"  {name:10s} {quick:>8s} / {full}")
    lines.append(
        "A rerun resumes from the cached pieces in <out>/<study>/cache/; "
        "<out>/index.md lists every figure and table."
    )
    return "\n".join(lines)


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fsji",
        description="Reproduce the tables and figures of the FSJI dissertation with romkit.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    rep = sub.add_parser(
        "reproduce",
        help="run one or more studies and write tables and figures",
        description="Run studies and write their tables, figures and a results index.",
        epilog=_run_times(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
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


def _check_out(out: Path) -> str | None:
    """One-line reason why ``out`` cannot take results, or ``None`` if it can."""
    if out.exists() and not out.is_dir():
        return f"--out {out} exists and is not a folder"
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".fsji-write-test-"):
            pass
    except OSError as exc:
        return f"cannot write to --out {out}: {exc.strerror or exc}"
    return None


def _error(message: str) -> None:
    print(f"fsji: {message}", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    """Run the ``fsji`` command; returns the process exit code."""
    parser = _build_parser()
    args = parser.parse_args(argv)

    if args.command == "list":
        for name in available_studies():
            print(f"{name:12s} {load_study(name).DESCRIPTION}")
        return 0

    names = args.studies or available_studies()
    for name in names:
        try:
            load_study(name)
        except ValueError as exc:
            parser.error(str(exc))
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers must be a positive integer; got {args.workers}.")
    problem = _check_out(args.out)
    if problem:
        _error(problem)
        return 2
    try:
        return _reproduce(names, args)
    except KeyboardInterrupt:
        _error("interrupted; rerun the same command to resume")
        return EXIT_INTERRUPTED


def _reproduce(names: list[str], args) -> int:
    from fsji_cases.cfd._foam import FoamNotFoundError
    from fsji_cases.studies import reproduce
    from fsji_cases.studies._index import write_index
    from fsji_cases.studies._resume import OutputInUseError
    from romkit.utils import make_executor, terminate_executor

    executor = make_executor(args.workers, args.scheduler)
    finished = False
    try:
        for name in names:
            print(f"[fsji] {name}: {load_study(name).DESCRIPTION}", flush=True)
            try:
                options = {"rerun": True} if getattr(args, "rerun", False) and name == "cfd" else {}
                report = reproduce(
                    name, args.out / name, quick=args.quick, executor=executor, **options
                )
            except FoamNotFoundError as exc:
                _error(f"{name}: {exc}")
                return 2
            except OutputInUseError as exc:
                _error(str(exc))
                return 3
            except OSError as exc:
                _error(f"{name}: cannot write results: {exc}")
                return 2
            print(f"[fsji] {report.line()}", flush=True)
        index = write_index(args.out)
        print(f"[fsji] results index: {index}", flush=True)
        finished = True
    finally:
        if finished:
            executor.shutdown(wait=True)
        else:  # interrupted or failed: do not wait for running tasks
            terminate_executor(executor)
        client = getattr(executor, "_romkit_client", None)
        if client is not None:
            client.close()
    return 0


if __name__ == "__main__":  # pragma: no cover
    try:
        sys.exit(main())
    except KeyboardInterrupt:  # Ctrl-C while argparse or an import was running
        _error("interrupted")
        os._exit(EXIT_INTERRUPTED)
