import concurrent.futures as cf

import numpy as np
import pandas as pd
import pytest

from romkit.utils import (
    SerialExecutor,
    atomic_save_npz,
    atomic_to_csv,
    atomic_write_json,
    check_array,
    check_positive,
    executor_map,
    make_executor,
)


def _square(x):
    return x * x


def test_check_array_names_argument():
    with pytest.raises(ValueError, match="`X` must be finite"):
        check_array([[1.0, np.nan]], "X")
    with pytest.raises(ValueError, match="`X` must be 2-D"):
        check_array(np.zeros((2, 2, 2)), "X", ndim=2)
    with pytest.raises(ValueError, match="`y` needs at least 3 rows"):
        check_array([1.0, 2.0], "y", min_rows=3)
    assert check_array([1, 2], "a").dtype == float


def test_check_positive():
    assert check_positive(2, "m") == 2.0
    for bad in (0, -1, np.nan, "x"):
        with pytest.raises(ValueError, match="`m`"):
            check_positive(bad, "m")
    assert check_positive(0, "d", strict=False) == 0.0


def test_serial_executor_keeps_exceptions():
    ex = SerialExecutor()
    fut = ex.submit(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        fut.result()
    assert ex.submit(_square, 3).result() == 9


def test_executor_map_order_and_callbacks():
    seen = []
    res = executor_map(_square, range(5), on_result=lambda i, r: seen.append((i, r)))
    assert res == [0, 1, 4, 9, 16]
    assert sorted(seen) == [(i, i * i) for i in range(5)]


def test_process_pool_matches_serial():
    ex = make_executor(workers=2)
    try:
        assert isinstance(ex, cf.ProcessPoolExecutor)
        assert executor_map(_square, range(6), ex) == [i * i for i in range(6)]
    finally:
        ex.shutdown()
    assert isinstance(make_executor(), SerialExecutor)
    with pytest.raises(ValueError, match="workers"):
        make_executor(workers=0)


def test_atomic_writes(tmp_path):
    df = pd.DataFrame({"a": [1, 2], "b": [0.5, 1.5]})
    p = atomic_to_csv(df, tmp_path / "sub" / "t.csv")
    pd.testing.assert_frame_equal(pd.read_csv(p), df)
    atomic_write_json(tmp_path / "x.json", {"v": np.arange(3)})
    assert (tmp_path / "x.json").read_text().count("2") == 1
    atomic_save_npz(tmp_path / "a.npz", x=np.ones(3))
    assert np.load(tmp_path / "a.npz")["x"].sum() == 3
    assert not list(tmp_path.rglob("*.tmp"))


def _blas_threads():
    from threadpoolctl import threadpool_info

    return [i["num_threads"] for i in threadpool_info() if i.get("user_api") == "blas"]


def test_process_workers_use_one_blas_thread():
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=2):  # the forked workers would inherit two (conftest: one)
        ex = make_executor(workers=2)
        try:
            threads = ex.submit(_blas_threads).result()
        finally:
            ex.shutdown()
    assert threads and all(t == 1 for t in threads)


def test_serial_executor_streams_results_as_each_task_finishes():
    # before: SerialExecutor ran every task inside submit(), so on_result (the
    # checkpoint) saw nothing until all tasks had run
    events = []

    def task(i):
        events.append(("run", i))
        return i

    executor_map(task, range(3), on_result=lambda i, r: events.append(("saved", i)))
    assert events == [("run", 0), ("saved", 0), ("run", 1), ("saved", 1), ("run", 2), ("saved", 2)]
    events.clear()
    it = SerialExecutor().map(task, range(3))
    assert events == []  # lazy
    assert next(it) == 0 and events == [("run", 0)]


def test_serial_executor_map_keeps_finished_results_on_failure():
    saved = []

    def task(i):
        if i == 2:
            raise RuntimeError("task 2 failed")
        return i

    with pytest.raises(RuntimeError, match="task 2"):
        executor_map(task, range(4), on_result=lambda i, r: saved.append(i))
    assert saved == [0, 1]


def test_atomic_writes_use_normal_permissions(tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        p = atomic_to_csv(pd.DataFrame({"a": [1]}), tmp_path / "t.csv")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o644  # mkstemp alone gives 0600


_ORPHAN_PARENT = """
import os, sys, time
from romkit.utils import make_executor

ex = make_executor(workers=2)
futs = [ex.submit(time.sleep, 600) for _ in range(2)]
time.sleep(0.5)
print(" ".join(str(p) for p in ex._processes), flush=True)
time.sleep(600)
"""


_CTRL_C_AT_FORK = """
import os, signal
from romkit.utils import make_executor

# Ctrl-C exactly while the parent forks a worker (the window a loaded machine widens)
os.register_at_fork(before=lambda: os.kill(os.getpid(), signal.SIGINT))
try:
    ex = make_executor(workers=2)
except KeyboardInterrupt:
    print("interrupted", flush=True)
else:
    print("not interrupted", flush=True)
    ex.shutdown()
"""


def test_ctrl_c_while_the_workers_fork_is_not_lost():
    import os
    import subprocess
    import sys
    from pathlib import Path

    from conftest import as_from_a_terminal

    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(root))
    done = subprocess.run(
        as_from_a_terminal([sys.executable, "-c", _CTRL_C_AT_FORK]),
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.stdout.split() == ["interrupted"], done.stdout + done.stderr
    assert "Exception ignored" not in done.stderr and "Traceback" not in done.stderr


def test_worker_processes_exit_when_the_parent_is_killed(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(root))
    proc = subprocess.Popen(
        [sys.executable, "-c", _ORPHAN_PARENT], env=env, stdout=subprocess.PIPE, text=True
    )
    try:
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert len(pids) == 2
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(30)

        def alive(pid):
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                return False
            # a zombie (exited, not yet reaped by init) counts as gone
            try:
                with open(f"/proc/{pid}/stat") as fh:
                    return fh.read().split(")")[-1].split()[0] != "Z"
            except FileNotFoundError:
                return False

        end = time.monotonic() + 60  # a guard against hangs, not a speed check
        while any(alive(p) for p in pids) and time.monotonic() < end:
            time.sleep(0.1)
        assert not any(alive(p) for p in pids)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stdout.close()
        for p in locals().get("pids", []):
            try:
                os.kill(p, signal.SIGKILL)
            except ProcessLookupError:
                pass
