"""romkit.load as an attacker would try it: crafted files are refused and nothing runs.

Every crafted file names what an exploit of a permissive loader would use
(standard-library classes whose ``__del__``/``close`` act on their attributes,
class paths reached through an allowed module, submodules imported by name,
decompression bombs, deep nesting, a wrong class, bad format versions). Each
must be refused with a ValueError naming the problem, while a victim file
stays, no marker file appears and no module is imported.
"""

import ast
import contextlib
import gc
import inspect
import io
import json
import struct
import sys
import textwrap
import tracemalloc
import warnings
import zipfile
import zlib

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, WhiteKernel
from sklearn.gaussian_process.kernels import ConstantKernel as C
from test_persistence import CASES, _assert_same_state, _rewrite_header

import romkit
from romkit import dynamics, stability
from romkit._persistence import _HEADER, MAX_DEPTH, _builtin_registry

X = np.linspace(0.0, 1.0, 12)[:, None]
X2 = np.random.default_rng(3).uniform(0.0, 1.0, (15, 2))
Y2 = np.column_stack([np.sin(3 * X2[:, 0]), X2[:, 1] ** 2])


def _header(tree, estimator):
    return {
        "format": "romkit-model",
        "format_version": 1,
        "versions": romkit._persistence._versions(),
        "estimator": estimator,
        "params": None,
        "tree": tree,
    }


def _write(path, tree, estimator="builtins:dict", arrays=None, header=None):
    """A model file with the given tree (and .npy members), as an attacker would write it."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for key, a in (arrays or {}).items():
            with zf.open(f"{key}.npy", "w") as f:
                np.lib.format.write_array(f, np.asarray(a), allow_pickle=False)
        zf.writestr(_HEADER, json.dumps(header or _header(tree, estimator)))
    return path


@pytest.fixture
def sentinels(tmp_path):
    """A victim file that must survive and a marker file that must not appear."""
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    marker = tmp_path / "marker.txt"
    romkit.load(romkit.save(romkit.PODBasis(), tmp_path / "warm.romkit"))  # registry imported
    modules = set(sys.modules)
    yield victim, marker
    gc.collect()  # any __del__ of a rebuilt object would run now
    assert victim.exists() and victim.read_text() == "keep me", "a crafted file deleted a file"
    assert not marker.exists(), "a crafted file ran a command"
    assert set(sys.modules) == modules, f"imported {sorted(set(sys.modules) - modules)}"


def _obj(_cls, **state):
    return {"__object__": _cls, "state": [[k, v] for k, v in state.items()]}


def _gadgets(victim, marker):
    """Trees that rebuild code-running objects in a loader that trusts module paths."""
    cmd = {"__list__": ["touch", str(marker)]}
    closer = dict(name=str(victim), delete=True, close_called=False, file=None)
    return {
        "tempfile closer (__del__ unlinks `name`)": _obj("tempfile:_TemporaryFileCloser", **closer),
        "closer reached through numpy": _obj("numpy:tempfile._TemporaryFileCloser", **closer),
        "closer reached through romkit": _obj(
            "romkit.utils:tempfile._TemporaryFileCloser", **closer
        ),
        "subprocess.Popen through numpy.f2py": _obj(
            "numpy.f2py:subprocess.Popen", args=cmd, _child_created=True, returncode=None
        ),
        "io.BytesIO through romkit": _obj("romkit._persistence:io.BytesIO"),
        "os.system": _obj("os:system"),
        "shutil.rmtree via romkit.utils": _obj("romkit.utils:shutil.rmtree", path=str(victim)),
        "weakref.finalize": _obj("weakref:finalize", func=cmd),
        "submodule import numpy.f2py.__main__": _obj("numpy.f2py.__main__:main"),
        "submodule import sklearn.externals": _obj("sklearn.externals._packaging.version:V"),
        "a romkit class by a prefix": _obj("romkit._kriging:np.lib.npyio.DataSource"),
        "a method named as class": _obj("romkit._kriging:Kriging.fit"),
        "named tuple of subprocess": {
            "__namedtuple__": "subprocess:CompletedProcess",
            "items": [cmd, 0],
        },
        "enum through romkit": {"__enum__": "romkit._kriging:Kriging", "value": 1},
        "a type": {"__type__": "subprocess:Popen"},
        "generator with a foreign bit generator": {
            "__generator__": "subprocess:Popen",
            "state": {"__dict__": []},
        },
        "random state with a foreign bit generator": {
            "__randomstate__": "os:system",
            "state": {"__dict__": []},
        },
        "object dtype": {"__dtype__": "O"},
        "gadget nested in a list of a registered class": _obj(
            "romkit._kriging:Kriging",
            optimization_runs_={"__list__": [_obj("tempfile:_TemporaryFileCloser", **closer)]},
        ),
        "gadget as a dict value": {
            "__dict__": [["x", _obj("tempfile:_TemporaryFileCloser", **closer)]]
        },
        "gadget as a dict key": {
            "__dict__": [[_obj("tempfile:_TemporaryFileCloser", **closer), 1]]
        },
        "gadget in an object array": {
            "__objarray__": [1],
            "items": [_obj("tempfile:_TemporaryFileCloser", **closer)],
        },
        "a saved `predict` replacing the method": _obj(
            "romkit._kriging:Kriging", predict=_obj("subprocess:Popen")
        ),
        "a plain `predict` shadowing the method": _obj("romkit._kriging:Kriging", predict=1.0),
        "`__class__` in the state": _obj("romkit._kriging:Kriging", __class__="os:system"),
        "`__dict__` in the state": _obj("romkit._kriging:Kriging", __dict__={"__dict__": []}),
        "an attribute outside the schema": _obj("romkit._kriging:Kriging", _hook=1),
        "a registered object where an array belongs": _obj(
            "romkit._pod:PODSurrogate", basis_=_obj("romkit._kriging:Kriging")
        ),
    }


GADGET_NAMES = sorted(_gadgets("v", "m"))


@pytest.mark.parametrize("name", GADGET_NAMES)
def test_crafted_objects_are_refused_and_nothing_runs(name, tmp_path, sentinels):
    victim, marker = sentinels
    tree = _gadgets(victim, marker)[name]
    root = tree.get("__object__", tree.get("__namedtuple__", "builtins:dict"))
    path = _write(tmp_path / "evil.romkit", tree, estimator=root)
    with pytest.raises(
        ValueError,
        match=r"refusing to load|never restored|must be|not one of NumPy|not a plain dtype",
    ) as err:
        romkit.load(path)
    assert "evil.romkit" in str(err.value)
    assert type(err.value) is ValueError  # no internal exception class leaks


def test_every_unregistered_class_of_a_file_is_named(tmp_path):
    tree = _obj(
        "romkit._kriging:Kriging",
        optimization_runs_={"__list__": [_obj("subprocess:Popen"), _obj("os:system")]},
    )
    path = _write(tmp_path / "two.romkit", tree, "romkit._kriging:Kriging")
    with pytest.raises(ValueError, match=r"refusing to load 'os:system', 'subprocess:Popen':"):
        romkit.load(path)


def test_the_file_gadget_is_real(tmp_path):
    """The tempfile closer, rebuilt as a permissive loader would, deletes the victim."""
    import tempfile

    victim = tmp_path / "victim.txt"
    victim.write_text("x")
    g = object.__new__(tempfile._TemporaryFileCloser)
    g.__dict__.update(name=str(victim), delete=True, close_called=False, file=open(victim))
    del g
    gc.collect()
    assert not victim.exists()


def test_submodules_are_never_imported(tmp_path):
    assert "numpy.f2py.__main__" not in sys.modules
    path = _write(
        tmp_path / "f2py.romkit", _obj("numpy.f2py.__main__:main"), "numpy.f2py.__main__:main"
    )
    with pytest.raises(ValueError, match="not a registered model class"):
        romkit.load(path)
    assert "numpy.f2py.__main__" not in sys.modules


@pytest.mark.parametrize("version", [True, False, -5, 0, 999, "1", 1.0, None, [1]])
def test_bad_format_versions_are_refused(version, tmp_path):
    path = romkit.save(romkit.PODBasis(), tmp_path / "pod.romkit")
    _rewrite_header(path, lambda h: h.update(format_version=version))
    pattern = "Upgrade romkit" if version == 999 else "format_version must be a positive integer"
    with pytest.raises(ValueError, match=pattern):
        romkit.load(path)


def test_the_header_class_and_the_tree_must_agree(tmp_path):
    k = romkit.Kriging().fit(X, np.sin(6 * X[:, 0]))
    path = romkit.save(k, tmp_path / "k.romkit")
    with pytest.raises(ValueError, match="holds a 'romkit._kriging:Kriging', not the expected"):
        romkit.load(path, expected=stability.SVMBoundary)
    assert isinstance(romkit.load(path, expected=(romkit.Kriging, romkit.PODBasis)), romkit.Kriging)
    _rewrite_header(path, lambda h: h.update(estimator="romkit.stability._svm:SVMBoundary"))
    with pytest.raises(ValueError, match="header says the model is .*SVMBoundary.*Kriging"):
        romkit.load(path)
    plain = _write(tmp_path / "plain.romkit", {"__list__": [1]}, "romkit._kriging:Kriging")
    with pytest.raises(ValueError, match="header says the model is .*Kriging"):
        romkit.load(plain)
    with pytest.raises(TypeError, match="`expected`"):
        romkit.load(plain, expected="Kriging")


def test_deep_nesting_is_refused_before_parsing(tmp_path):
    depth = 100_000
    raw = '{"__list__": [' * depth + "1" + "]}" * depth
    text = (
        '{"format": "romkit-model", "format_version": 1, "versions": {}, '
        f'"estimator": "builtins:list", "params": null, "tree": {raw}}}'
    )
    path = tmp_path / "deep.romkit"
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(_HEADER, text)
    with pytest.raises(ValueError, match=r"nested more than the MAX_DEPTH limit of 200 levels"):
        romkit.load(path)
    for n in (150, 400):  # parsed by json (under its recursion limit), refused by ours
        deep = _write(tmp_path / f"deep{n}.romkit", _nest(n), "builtins:list")
        with pytest.raises(ValueError, match=r"nested more than the MAX_DEPTH limit"):
            romkit.load(deep)
    ok = _write(tmp_path / "ok.romkit", _nest(10), "builtins:list")
    assert romkit.load(ok) == _nest_value(10)
    assert MAX_DEPTH >= 100


def _nest(n):
    node = 1
    for _ in range(n):
        node = {"__list__": [node]}
    return node


def _nest_value(n):
    v = 1
    for _ in range(n):
        v = [v]
    return v


def _bomb_member(chunks=255):
    """A .npy member (~4 MB deflated) that inflates to ~4 GiB of zeros, never inflated here.

    The deflate stream is one compressed block of 16 MiB of zeros repeated
    ``chunks`` times (full flushes make the blocks independent), so writing it
    costs two compressions, not 4 GiB.
    """
    chunk = 2**24
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "<f8", "fortran_order": False, "shape": (chunks * chunk // 8,)}
    )
    npy_header = buf.getvalue()
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    first = c.compress(npy_header + bytes(chunk)) + c.flush(zlib.Z_FULL_FLUSH)
    block = c.compress(bytes(chunk)) + c.flush(zlib.Z_FULL_FLUSH)
    data = first + block * (chunks - 1) + c.flush()
    size = len(npy_header) + chunks * chunk
    assert size < 2**32
    return data, size, 0  # (the CRC is never checked: the member is refused unread)


def _zip(path, members):
    """Write a zip by hand: ``members`` maps name -> bytes (stored) or (deflated, size, crc)."""
    entries = []
    with open(path, "wb") as f:
        for name, payload in members.items():
            if isinstance(payload, bytes):
                data, size, crc, method = payload, len(payload), zlib.crc32(payload), 0
            else:
                (data, size, crc), method = payload, 8
            raw = name.encode()
            entries.append((raw, f.tell(), data, size, crc, method))
            f.write(
                struct.pack(
                    "<4s5H3L2H",
                    b"PK\x03\x04",
                    20,
                    0,
                    method,
                    0,
                    0,
                    crc,
                    len(data),
                    size,
                    len(raw),
                    0,
                )  # fmt: skip
                + raw
                + data
            )
        cd_offset = f.tell()
        for raw, offset, data, size, crc, method in entries:
            f.write(
                struct.pack(
                    "<4s6H3L5H2L",
                    b"PK\x01\x02",
                    20,
                    20,
                    0,
                    method,
                    0,
                    0,
                    crc,
                    len(data),
                    size,
                    len(raw),
                    0,
                    0,
                    0,
                    0,
                    0,
                    offset,
                )  # fmt: skip
                + raw
            )
        cd_size = f.tell() - cd_offset
        n = len(entries)
        f.write(struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, n, n, cd_size, cd_offset, 0))
    return path


def _npy(a):
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asarray(a), allow_pickle=False)
    return buf.getvalue()


def _peak(fn):
    tracemalloc.start()
    try:
        fn()
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak


def test_decompression_bomb_is_refused_before_inflating(tmp_path):
    header = json.dumps(_header({"__ndarray__": "a0"}, "numpy:ndarray")).encode()
    bomb = _bomb_member()
    path = _zip(tmp_path / "bomb.romkit", {"a0.npy": bomb, _HEADER: header})
    assert path.stat().st_size < 8 * 2**20 and bomb[1] > 4 * 10**9  # ~4 MB -> ~4 GB

    def load():
        with pytest.raises(ValueError, match=r"max_bytes limit of 1073741824 bytes.*max_bytes="):
            romkit.load(path)

    assert _peak(load) < 32 * 2**20  # refused without allocating the 4 GB


def test_unused_members_are_never_read(tmp_path):
    """A bomb member the tree does not reference costs nothing."""
    header = json.dumps(_header({"__ndarray__": "a1"}, "numpy:ndarray")).encode()
    members = {"a0.npy": _bomb_member(), "a1.npy": _npy(np.arange(3.0)), _HEADER: header}
    path = _zip(tmp_path / "bomb_unused.romkit", members)
    out = {}
    peak = _peak(lambda: out.update(a=romkit.load(path)))
    np.testing.assert_array_equal(out["a"], np.arange(3.0))
    assert peak < 32 * 2**20


def test_huge_array_headers_are_refused_before_reading(tmp_path):
    """A tiny member whose .npy header declares 8 TB: refused from the header."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "<f8", "fortran_order": False, "shape": (10**6, 10**6)}
    )
    path = tmp_path / "huge.romkit"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("a0.npy", buf.getvalue() + bytes(64))
        zf.writestr(_HEADER, json.dumps(_header({"__ndarray__": "a0"}, "numpy:ndarray")))
    with pytest.raises(ValueError, match=r"max_bytes limit.*at least 8000000000000"):
        romkit.load(path)
    with pytest.raises(ValueError, match="declares 8000000000000 bytes in its header"):
        romkit.load(path, max_bytes=2**62)  # a budget that allows it: the member is too short


def test_member_size_must_match_its_array_header(tmp_path):
    path = tmp_path / "lie.romkit"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("a0.npy", _npy(np.arange(100.0))[:-80])  # header says 800 bytes
        zf.writestr(_HEADER, json.dumps(_header({"__ndarray__": "a0"}, "numpy:ndarray")))
    with pytest.raises(ValueError, match="declares 800 bytes in its header"):
        romkit.load(path)


def test_max_bytes_is_a_budget_for_all_arrays(tmp_path):
    a = np.arange(1000.0)
    path = romkit.save({"a": a, "b": a + 1}, tmp_path / "two.romkit")
    assert romkit.load(path, max_bytes=16000)["b"][0] == 1.0
    with pytest.raises(ValueError, match="max_bytes limit of 15999"):
        romkit.load(path, max_bytes=15999)
    with pytest.raises(ValueError, match="`max_bytes`"):
        romkit.load(path, max_bytes=-1)


def test_oversized_header_is_refused_before_reading(tmp_path):
    path = tmp_path / "big_header.romkit"
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(_HEADER, b" " * (romkit._persistence.MAX_HEADER_BYTES + 1))
    with pytest.raises(ValueError, match="MAX_HEADER_BYTES limit"):
        romkit.load(path)


def test_object_dtype_members_are_refused(tmp_path):
    path = tmp_path / "obj.romkit"
    with zipfile.ZipFile(path, "w") as zf:
        buf = io.BytesIO()
        np.lib.format.write_array_header_1_0(
            buf, {"descr": "|O", "fortran_order": False, "shape": (1,)}
        )
        zf.writestr("a0.npy", buf.getvalue() + b"\x80\x04N.")
        zf.writestr(_HEADER, json.dumps(_header({"__ndarray__": "a0"}, "numpy:ndarray")))
    with pytest.raises(ValueError, match="not a plain dtype"):
        romkit.load(path)


def test_inconsistent_svc_state_is_refused(tmp_path):
    """libsvm trusts the shapes of an SVC's arrays: a file cannot make them disagree."""
    rng = np.random.default_rng(0)
    Xs = rng.uniform(-1, 1, (30, 2))
    m = stability.SVMBoundary().fit(Xs, (np.hypot(*Xs.T) > 0.6).astype(int))
    m.svc_._n_support = m.svc_._n_support * 50  # would read past the support vectors
    path = romkit.save(m, tmp_path / "svm.romkit")
    with pytest.raises(ValueError, match="SVC's support vectors, coefficients and classes"):
        romkit.load(path)


def test_corrupt_generator_state_is_a_clear_error(tmp_path):
    path = romkit.save({"g": np.random.default_rng(1)}, tmp_path / "g.romkit")

    def change(h):
        h["tree"]["__dict__"][0][1]["state"]["__dict__"][0][1] = "MT19937"

    _rewrite_header(path, change)
    with pytest.raises(ValueError, match="invalid random generator state"):
        romkit.load(path)


# --------------------------------------------------------------------------
# round trips
# --------------------------------------------------------------------------
def _gpr_surrogate():
    gpr = GaussianProcessRegressor(C() * RBF() + WhiteKernel(), random_state=3)
    P = np.sin(np.outer(X[:, 0], np.arange(1, 31)))
    return romkit.PODSurrogate(romkit.PODBasis(n_components=3), regressor=gpr).fit(X, P)


def _regularized():
    u = np.sin(np.linspace(0, 20, 300))[:, None]
    y = np.convolve(u[:, 0], np.exp(-np.arange(15) / 4.0))[:300, None]
    return dynamics.RegularizedVolterra(order=1, memory=15, dt=0.1).fit(u, y)


EXTRA = {
    "PODSurrogate-GaussianProcessRegressor": (_gpr_surrogate, lambda m: m.predict(X + 0.02)),
    "RegularizedVolterra": (_regularized, lambda m: m.predict(np.cos(np.arange(50.0))[:, None])),
    "Kriging-matern-nugget": (
        lambda: romkit.Kriging(poly=2, corr="matern52", nugget=1e-6, random_state=0).fit(
            X, np.column_stack([np.sin(6 * X[:, 0]), X[:, 0] ** 2])
        ),
        lambda m: m.predict(X + 0.03),
    ),
    "CoKriging-per-output": (
        lambda: romkit.CoKriging(shared_theta=False, poly_diff=0).fit(
            X2, Y2 * 0.5, X2[:8], Y2[:8] * 1.1
        ),
        lambda m: m.predict(X2 + 0.01),
    ),
    "PODSurrogate-separate-functionals": (
        lambda: romkit.PODSurrogate(
            romkit.PODBasis(energy=0.99), mode_groups="separate", functionals=np.ones((2, 30))
        ).fit(X, np.sin(np.outer(X[:, 0] + 0.3, np.arange(1, 31)))),
        lambda m: m.predict_integrated(X + 0.01),
    ),
    "StepResponseModel-impulse": (
        lambda: dynamics.StepResponseModel(
            np.exp(-np.arange(20.0) / 4)[:, None, None], dt=0.1, kind="impulse"
        ).fit(),
        lambda m: m.predict(np.sin(np.arange(40.0))[:, None]),
    ),
    "SVMBoundary-bounds": (
        lambda: stability.SVMBoundary(bounds=[[-1, 1], [-1, 1]]).fit(
            *(lambda Z: (Z, (Z.sum(1) > 0).astype(int)))(
                np.random.default_rng(1).uniform(-1, 1, (30, 2))
            )
        ),
        lambda m: m.decision_function(np.zeros((3, 2))),
    ),
}


@pytest.mark.parametrize("name", sorted(EXTRA))
def test_round_trip_bit_identical(name, tmp_path):
    build, predict = EXTRA[name]
    with _quiet():
        model = build()
    expected = np.asarray(predict(model))
    loaded = romkit.load(romkit.save(model, tmp_path / "m.romkit"), expected=type(model))
    _assert_same_state(_states(vars(model)), _states(vars(loaded)))
    np.testing.assert_array_equal(np.asarray(predict(loaded)), expected)


def _states(obj):
    """A copy of a model's attribute tree with random generators replaced by their states."""
    if isinstance(obj, np.random.RandomState):
        return ("RandomState", _states(obj.get_state(legacy=False)))
    if isinstance(obj, np.random.Generator):
        return ("Generator", _states(obj.bit_generator.state))
    if isinstance(obj, dict):
        return {k: _states(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return type(obj)(_states(v) for v in obj)
    if hasattr(obj, "__dict__") and not isinstance(obj, type):
        return (type(obj), _states(vars(obj)))
    return obj


@contextlib.contextmanager
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_smt_regressor_saves_unfitted_and_says_why_not_fitted(tmp_path):
    m = romkit.SMTRegressor("KRG", options={"poly": "constant"})
    loaded = romkit.load(romkit.save(m, tmp_path / "smt.romkit"))
    assert loaded.get_params() == m.get_params()
    pytest.importorskip("smt")
    with _quiet():
        m.fit(X, np.sin(6 * X[:, 0]))
    with pytest.raises(TypeError, match=r"`SMTRegressor.model_`: a trained SMT model cannot"):
        romkit.save(m, tmp_path / "smt_fitted.romkit")


def test_object_arrays_of_models_round_trip(tmp_path):
    arr = np.empty(2, dtype=object)
    arr[:] = [romkit.PODBasis(n_components=1), romkit.PODBasis(n_components=2)]
    out = romkit.load(romkit.save({"models": arr}, tmp_path / "arr.romkit"))
    assert [m.n_components for m in out["models"]] == [1, 2]


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")  # third-party GP
def test_gaussian_process_random_state_is_saved_as_plain_state(tmp_path):
    gpr = GaussianProcessRegressor(random_state=np.random.RandomState(5)).fit(X, X[:, 0])
    gpr._rng.standard_normal()  # a cached Gaussian: has_gauss = 1
    path = romkit.save(gpr, tmp_path / "gpr.romkit")
    loaded = romkit.load(path)
    assert type(loaded._rng) is np.random.RandomState
    assert loaded._rng.standard_normal(4).tolist() == gpr._rng.standard_normal(4).tolist()
    with zipfile.ZipFile(path) as zf:
        tree = json.loads(zf.read(_HEADER))["tree"]
    rng_node = dict(tree["state"])["_rng"]
    assert rng_node["__randomstate__"] == "numpy.random._mt19937:MT19937"


def test_registry_covers_every_attribute_the_romkit_classes_set():
    """Each ``self.x = ...`` in a registered romkit class is in its schema (else save fails)."""
    missing = {}
    for name, entry in _builtin_registry().items():
        if not name.startswith("romkit"):
            continue
        attrs = set()
        for k in entry.cls.__mro__:
            if not k.__module__.startswith("romkit"):
                continue
            tree = ast.parse(textwrap.dedent(inspect.getsource(k)))
            for node in ast.walk(tree):
                if (
                    isinstance(node, ast.Attribute)
                    and isinstance(node.ctx, ast.Store)
                    and isinstance(node.value, ast.Name)
                    and node.value.id == "self"
                ):
                    attrs.add(node.attr)
        if entry.kind == "object":
            attrs |= set(inspect.signature(entry.cls.__init__).parameters) - {"self"}
        gap = attrs - set(entry.attributes) - set(entry.notes)  # notes: refused on purpose
        if gap:
            missing[name] = sorted(gap)
    assert not missing, f"add these attributes to the romkit persistence registry: {missing}"


def test_every_public_estimator_class_is_registered():
    from sklearn.base import BaseEstimator

    names = set(_builtin_registry())
    skipped = {"romkit.dynamics._base:SignalModel"}  # the abstract base of the dynamic models
    for mod in (romkit, dynamics, stability):
        for attr in mod.__all__:
            obj = getattr(mod, attr)
            if isinstance(obj, type) and issubclass(obj, BaseEstimator):
                key = f"{obj.__module__}:{obj.__qualname__}"
                assert key in names or key in skipped, key


# --------------------------------------------------------------------------
# register_model_type
# --------------------------------------------------------------------------
def _double(x):
    return 2 * x


def _half(x):
    return x / 2


class Scaled:
    """A user model: a fitted Kriging and a transform pair chosen by code."""

    def __init__(self, transform=None):
        self.transform = transform

    def fit(self, X, y):
        self.model_ = romkit.Kriging().fit(X, self.transform[0](y))
        self.scale_ = float(np.std(y))
        self.history_ = [1, 2]
        return self

    def predict(self, X):
        return self.transform[1](self.model_.predict(X))


class Shadow:
    def predict(self):  # pragma: no cover - never called
        return 0


class WithDel:
    def __del__(self):  # pragma: no cover - never called
        pass


romkit.register_model_type(
    Scaled,
    {
        "transform": {"none": None, "double": (_double, _half)},
        "model_": romkit.Kriging,
        "scale_": float,
        "history_": list[int],
    },
)


def test_registered_user_class_round_trip_with_functions_from_code(tmp_path):
    m = Scaled((_double, _half)).fit(X, np.sin(6 * X[:, 0]))
    path = romkit.save(m, tmp_path / "scaled.romkit")
    loaded = romkit.load(path, expected=Scaled)
    assert loaded.transform[0] is _double and loaded.transform[1] is _half
    np.testing.assert_array_equal(loaded.predict(X), m.predict(X))
    with zipfile.ZipFile(path) as zf:
        state = dict(json.loads(zf.read(_HEADER))["tree"]["state"])
    assert state["transform"] == {"__choice__": "double"}  # only the label is in the file
    # registering the same schema again is harmless; another schema is refused
    romkit.register_model_type(
        Scaled,
        {
            "transform": {"none": None, "double": (_double, _half)},
            "model_": romkit.Kriging,
            "scale_": float,
            "history_": list[int],
        },
    )
    with pytest.raises(ValueError, match="registered already with another schema"):
        romkit.register_model_type(Scaled, {"model_": romkit.Kriging})


def test_registered_schema_is_enforced_on_load(tmp_path):
    m = Scaled((_double, _half)).fit(X, np.sin(6 * X[:, 0]))
    path = romkit.save(m, tmp_path / "scaled.romkit")

    def edit(key, value):
        def change(h):
            h["tree"]["state"] = [[k, value if k == key else v] for k, v in h["tree"]["state"]]

        _rewrite_header(path, change)

    edit("transform", {"__choice__": "os.system"})
    with pytest.raises(ValueError, match=r"`model.transform` must be one of the labels"):
        romkit.load(path)
    edit("transform", {"__choice__": "double"})
    edit("history_", {"__list__": [1, "two"]})
    with pytest.raises(ValueError, match=r"`model.history_\[1\]` must be int"):
        romkit.load(path)
    edit("history_", {"__list__": [1, True]})  # bool is not an int here
    with pytest.raises(ValueError, match=r"`model.history_\[1\]` must be int"):
        romkit.load(path)
    edit("history_", {"__list__": []})
    edit("model_", _obj("romkit._pod:PODBasis"))
    with pytest.raises(ValueError, match=r"`model.model_` must be Kriging"):
        romkit.load(path)


def test_saving_what_the_schema_does_not_allow_is_a_clear_error(tmp_path):
    m = Scaled((_half, _double)).fit(X, np.sin(6 * X[:, 0]))  # not a pair of the table
    with pytest.raises(TypeError, match=r"`Scaled.transform`: expected one of 'none', 'double'"):
        romkit.save(m, tmp_path / "bad.romkit")
    m = Scaled((_double, _half)).fit(X, np.sin(6 * X[:, 0]))
    m.extra_ = 1
    with pytest.raises(TypeError, match=r"`Scaled.extra_`: Scaled has no attribute 'extra_'"):
        romkit.save(m, tmp_path / "bad.romkit")
    with pytest.raises(TypeError, match="register_model_type"):
        romkit.save(Shadow(), tmp_path / "bad.romkit")
    assert not (tmp_path / "bad.romkit").exists()


def test_register_model_type_refuses_unsafe_schemas():
    with pytest.raises(ValueError, match="would shadow Shadow.predict"):
        romkit.register_model_type(Shadow, {"predict": "plain"})
    with pytest.raises(TypeError, match="defines __del__"):
        romkit.register_model_type(WithDel, {})
    with pytest.raises(TypeError, match="functions, types and modules cannot be restored"):
        romkit.register_model_type(Shadow, {"f": type(_double)})
    with pytest.raises(TypeError, match="built-in types"):
        romkit.register_model_type(dict, {})
    with pytest.raises(ValueError, match="registered by romkit already"):
        romkit.register_model_type(romkit.Kriging, {})

    def local():
        class Inner:
            pass

        return Inner

    with pytest.raises(TypeError, match="inside a function"):
        romkit.register_model_type(local(), {})


@pytest.fixture
def user_registry():
    """Restore the registered user classes after a test that registers its own."""
    saved = dict(romkit._persistence._USER_REGISTRY)
    yield
    romkit._persistence._USER_REGISTRY.clear()
    romkit._persistence._USER_REGISTRY.update(saved)


def test_fsji_steady_loads_rom_saves_through_register_model_type(tmp_path, user_registry):
    """What the case package's ROM study can call instead of pickle (see the report)."""
    fsji = pytest.importorskip("fsji_cases.loads_rom")
    from fsji_cases.loads_rom import PerOutputKriging, SteadyLoadsROM

    def to_g(X, cp):
        return np.log(cp + 2.0)

    def from_g(X, g):
        return np.exp(g) - 2.0

    register_fsji_types(fsji, {"cp": None, "log_pq": (to_g, from_g)})
    rng = np.random.default_rng(0)
    Xd = rng.uniform(0, 1, (14, 2))
    cp = np.sin(np.outer(Xd[:, 0] + Xd[:, 1], np.arange(1, 21) / 4))
    L = np.vstack([np.full(20, 1 / 20), np.linspace(0, 1, 20) / 20])
    loads = cp @ L.T
    field = romkit.PODSurrogate(romkit.PODBasis(n_components=3), romkit.Kriging(), functionals=L)
    rom = SteadyLoadsROM(
        field,
        {
            "direct_per_output": PerOutputKriging(romkit.Kriging()),
            "direct_shared": romkit.Kriging(),
        },
        ["integrated", "direct_per_output"],
        field_transform=(to_g, from_g),
    )
    with _quiet():
        rom.fit(Xd, cp, loads)
    buf = io.BytesIO()  # the bytes a worker can return, for the parent to store
    romkit.save(rom, buf)
    path = tmp_path / "steady_model.romkit"
    path.write_bytes(buf.getvalue())
    loaded = romkit.load(path, expected=SteadyLoadsROM)
    assert type(romkit.load(io.BytesIO(buf.getvalue()))) is SteadyLoadsROM
    np.testing.assert_array_equal(loaded.predict_loads(Xd + 0.01), rom.predict_loads(Xd + 0.01))
    np.testing.assert_array_equal(loaded.predict_fields(Xd), rom.predict_fields(Xd))


def register_fsji_types(loads_rom, transforms):
    """The registration the ROM study needs (``transforms``: its field-transform table)."""
    from romkit import Kriging, PODSurrogate

    reg = romkit._persistence._USER_REGISTRY
    for cls in (loads_rom.PerOutputKriging, loads_rom.VaryingOutputs, loads_rom.SteadyLoadsROM):
        reg.pop(f"{cls.__module__}:{cls.__qualname__}", None)  # this test registers anew
    romkit.register_model_type(
        loads_rom.PerOutputKriging,
        {
            "estimator": Kriging | None,
            "groups_": list[np.ndarray],
            "estimators_": list[Kriging],
            "_single": bool,
            "_takes": "plain",
            "n_outputs_": int,
            "n_features_in_": int,
            "feature_names_in_": np.ndarray,
        },
    )
    romkit.register_model_type(
        loads_rom.VaryingOutputs,
        {
            "regressor": object | None,
            "rtol": float,
            "constant_": np.ndarray,
            "varying_": np.ndarray,
            "regressor_": object | None,
            "n_features_in_": int,
            "feature_names_in_": np.ndarray,
        },
    )
    romkit.register_model_type(
        loads_rom.SteadyLoadsROM,
        {
            "field_model": PODSurrogate,
            "load_models": dict[str, object] | None,
            "choice": list[str] | tuple[str, ...] | None,
            "field_transform": transforms,
            "field_model_": PODSurrogate,
            "load_models_": dict[str, tuple[list[int], object]],
            "choice_": tuple[str, ...],
            "n_loads_": int,
            "mode_loads_": np.ndarray,
            "mean_loads_": np.ndarray,
        },
    )


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_existing_cases_still_load_with_expected_class(tmp_path):
    for name in ("Kriging", "SVMBoundary", "PODSurrogate"):
        model = CASES[name][0]()
        path = romkit.save(model, tmp_path / f"{name}.romkit")
        assert type(romkit.load(path, expected=type(model))) is type(model)
