"""Command-line entry point: ``fsji reproduce <study> [--quick] [--out DIR] ...``."""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from fsji_cases import __version__
from fsji_cases.errors import FoamNotFoundError, OutputInUseError
from fsji_cases.studies import available_studies, reproduce, run_times, study_info

#: Exit code of a run stopped by Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130


def _version() -> str:
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("fsji-romkit")
    except PackageNotFoundError:  # running from a source tree
        return __version__


def _fmt_seconds(s: float) -> str:
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.1f} h"


def _conditions(times: dict) -> str:
    """How the times were measured, said once when both modes were measured alike."""
    notes = {m: str(n).split(":", 1)[-1].strip() for m, n in times.get("notes", {}).items()}
    if notes and len(set(notes.values())) == 1:
        return next(iter(notes.values()))
    return times["conditions"]


def _plan(names: list[str], quick: bool) -> list[str]:
    """One line per study with its run time measured on one core (or "not measured")."""
    times = run_times()
    mode = "quick" if quick else "full"
    total, missing, lines = 0.0, [], []
    for name in names:
        t = times[mode].get(name)
        if t is None:
            lines.append(f"  {name:12s} {'not measured':>9s}")
            missing.append(name)
        else:
            total += float(t)
            lines.append(f"  {name:12s} {_fmt_seconds(float(t)):>9s}")
    if not missing:
        lines.append(f"  {'total':12s} {_fmt_seconds(total):>9s}")
    elif len(missing) == len(names):
        lines.append(f"  {'total':12s} not measured")
    else:
        lines.append(f"  {'total':12s} {_fmt_seconds(total):>9s} + {', '.join(missing)}")
    if times["conditions"]:
        lines.append(f"  (measured {_conditions(times)})")
    for name in missing:
        est = study_info(name).get("RUN_TIME", ("?", "?"))[0 if quick else 1]
        lines.append(f"  {name} {mode}: not measured; a rough earlier estimate: {est}")
    return lines


def _run_times() -> str:
    lines = ["measured run time of each study, quick / full:"]
    quick, full = _plan(available_studies(), True), _plan(available_studies(), False)
    n = len(available_studies()) + 1  # the study lines and the total
    for q, f in zip(quick[:n], full[:n], strict=True):
        lines.append(f"{q:<40s} / {f.strip().split(None, 1)[1]}")
    lines += list(dict.fromkeys(quick[n:] + full[n:]))  # the conditions line once
    lines.append(
        "`fsji reproduce` without a study name prints this plan and runs nothing; "
        "`fsji reproduce all` runs every study, `fsji reproduce --quick` every quick run. "
        "A rerun resumes from the cached pieces in <out>/<study>/cache/ (`fsji clean` removes "
        "those of other settings or code); <out>/index.md lists every figure and table."
    )
    return "\n".join(lines)


def _out_dir(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError("must be a folder name, not empty")
    return Path(text)


def _build_parser(with_times: bool = True) -> argparse.ArgumentParser:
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
        epilog=_run_times() if with_times else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    rep.add_argument(
        "studies",
        nargs="*",
        metavar="study",
        help=f"studies to run, or `all` ({', '.join(available_studies())}); none: print the plan",
    )
    rep.add_argument("--quick", action="store_true", help="same code path on less data (minutes)")
    rep.add_argument(
        "--rerun",
        action="store_true",
        help="cfd study: run the OpenFOAM cases instead of drawing the shipped results",
    )
    rep.add_argument(
        "--out", default="results", type=_out_dir, help="output folder (default: results)"
    )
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
    cl = sub.add_parser(
        "clean",
        help="remove cached pieces of other settings or code versions",
        description="Remove the cache folders (<out>/<study>/cache/<name>-<key>/) that neither "
        "the last quick nor the last full run of the current code uses.",
    )
    cl.add_argument("studies", nargs="*", metavar="study", help="studies (default: all)")
    cl.add_argument("--out", default="results", type=_out_dir, help="output folder")
    cl.add_argument("--dry-run", action="store_true", help="list what would be removed")
    return parser


#: Seconds to wait for a Dask scheduler before giving up.
SCHEDULER_TIMEOUT = 5


def _make_executor(args):
    """Build the executor of ``--workers`` / ``--scheduler`` (a scheduler must answer soon)."""
    from romkit.utils import make_executor  # lazy: numpy; `fsji list` / `--version` stay fast

    if not args.scheduler:
        return make_executor(args.workers, None)
    try:
        from distributed import Client
    except ImportError:
        raise _CliError(
            '--scheduler needs dask.distributed; install the extra: pip install "fsji-romkit[dask]"'
        ) from None
    import logging

    # a failed connection logs its own traceback; the one line below says it all
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    try:
        client = Client(args.scheduler, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise _CliError(
            f"cannot reach the Dask scheduler at --scheduler {args.scheduler} within "
            f"{SCHEDULER_TIMEOUT} s ({reason[:120]})"
        ) from None
    executor = client.get_executor()
    executor._romkit_client = client  # closed with the executor (see _reproduce)
    return executor


class _CliError(Exception):
    """A problem reported as one line and exit code 2."""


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
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = _build_parser(with_times="-h" in argv or "--help" in argv)
    args = parser.parse_args(argv)

    if args.command == "list":
        for name in available_studies():
            print(f"{name:12s} {study_info(name)['DESCRIPTION']}")
        return 0

    names = list(args.studies)
    for name in names:
        if name != "all" and name not in available_studies():
            parser.error(
                f"unknown study {name!r}; available studies: {', '.join(available_studies())}"
            )
    if "all" in names or (not names and args.command == "clean"):
        names = available_studies()
    if args.command == "clean":
        return _clean(names, args)

    if not names and not args.quick:
        print("fsji reproduce: the full run of every study would take:")
        print("\n".join(_plan(available_studies(), False)))
        print(
            "Nothing was run. Start it with `fsji reproduce all`, run the quick versions "
            "with `fsji reproduce --quick`, or name studies: `fsji reproduce rom`."
        )
        return 0
    names = names or available_studies()
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers must be a positive integer; got {args.workers}.")
    problem = _check_out(args.out)
    if problem:
        _error(problem)
        return 2
    try:
        return _reproduce(names, args)
    except _CliError as exc:
        _error(str(exc))
        return 2
    except KeyboardInterrupt:
        _error("interrupted; rerun the same command to resume")
        return EXIT_INTERRUPTED


def _clean(names: list[str], args) -> int:
    from fsji_cases.studies._resume import clean_caches  # lazy: pandas, only `fsji clean`

    total = 0
    for name in names:
        for path, size in clean_caches(args.out / name, dry_run=args.dry_run):
            total += size
            print(f"{'would remove' if args.dry_run else 'removed'} {path} ({size / 1e6:.1f} MB)")
    verb = "would free" if args.dry_run else "freed"
    print(f"[fsji] clean: {verb} {total / 1e6:.1f} MB")
    return 0


def _reproduce(names: list[str], args) -> int:
    # lazy: pandas and numpy, only for a run; `fsji list` / `--version` stay fast
    from fsji_cases.studies._index import write_index
    from romkit.utils import terminate_executor

    executor = _make_executor(args)
    if len(names) > 1:
        print(f"[fsji] plan ({'quick' if args.quick else 'full'} runs):", flush=True)
        print("\n".join(_plan(names, args.quick)), flush=True)
    finished = False
    try:
        for name in names:
            print(f"[fsji] {name}: {study_info(name)['DESCRIPTION']}", flush=True)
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
            for line in report.warning_lines():
                print(f"[fsji] {line}", file=sys.stderr, flush=True)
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
