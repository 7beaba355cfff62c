"""The Python API on its own: scenarios, errors, indices and tables (no CLI needed)."""

import importlib.metadata
import pathlib
import re
import subprocess
import sys
import warnings

import numpy as np
import pyarrow as pa
import pytest

import graspopt

from conftest import REPO

# Example 1 of the paper (rolling) over a 4 x 5 grid of force and curvature.
EX1 = """
name = "ex1_grid"

[sweep]
fx = { from = 1, to = 4, steps = 4 }
kappa = { from = -100, to = 300, steps = 5 }

[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = ["fx", 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = "kappa"
mode = "rolling"

[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = ["-fx", 0]
[finger.contact]
point = [-0.02, 0]
normal = "pi"
curvature = "kappa"
mode = "rolling"
"""


@pytest.fixture(scope="module")
def ex1():
    return graspopt.loads(EX1)


def test_import_needs_no_data_stack():
    code = (
        "import sys, graspopt; "
        "bad = [m for m in ('pyarrow', 'polars', 'pandas', 'numpy') if m in sys.modules]; "
        "print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_version_is_the_crates():
    cargo = (REPO / "Cargo.toml").read_text()
    crate = re.search(r'^version = "([^"]+)"', cargo, re.M).group(1)
    assert graspopt.__version__ == crate
    assert importlib.metadata.version("graspopt") == crate


def test_scenario_properties(ex1):
    assert ex1.name == "ex1_grid"
    assert ex1.size == 20
    assert ex1.variables == ["fx", "kappa"]
    cols = ex1.columns
    assert cols[:4] == ["index", "fx", "kappa", "status"]
    assert "lambda_min" in cols and "f2_ok" in cols
    assert isinstance(cols, list)
    assert "ex1_grid" in repr(ex1)


def test_every_function_has_a_docstring():
    objects = [graspopt, graspopt.load, graspopt.loads, graspopt.Scenario, graspopt.Table]
    objects += [getattr(graspopt.Scenario, n) for n in
                ("name", "size", "variables", "columns", "analyze", "sweep", "evaluate", "best")]
    objects += [getattr(graspopt.Table, n) for n in
                ("column_names", "to_arrow", "to_pandas", "__arrow_c_stream__",
                 "__arrow_c_schema__")]
    for obj in objects:
        assert obj.__doc__ and len(obj.__doc__.strip()) > 10, obj
    assert graspopt.ScenarioError.__doc__


def test_the_package_ships_type_stubs():
    root = pathlib.Path(graspopt.__file__).parent
    assert (root / "py.typed").is_file()
    stub = (root / "__init__.pyi").read_text()
    for name in ("class Scenario", "class Table", "class ScenarioError(ValueError)",
                 "def load", "def loads", "def analyze", "def sweep", "def evaluate", "def best",
                 "def __arrow_c_stream__", "__version__"):
        assert name in stub, name


def test_the_stubs_say_what_the_module_has():
    import ast
    root = pathlib.Path(graspopt.__file__).parent
    tree = ast.parse((root / "__init__.pyi").read_text())
    exported = next(
        ast.literal_eval(node.value) for node in tree.body
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in node.targets)
    )
    assert exported == graspopt.__all__
    classes = {node.name: node for node in tree.body if isinstance(node, ast.ClassDef)}
    for name in ("Scenario", "Table"):
        decorators = [getattr(d, "id", None) for d in classes[name].decorator_list]
        assert "final" in decorators, name
        with pytest.raises(TypeError):
            type("Sub", (getattr(graspopt, name),), {})


def test_scenario_error_names_string_field_and_value():
    text = EX1.replace("tip_radius = 0.005\nstiffness = [1, 1]\nforce = [\"-fx\", 0]",
                       "tip_radius = -0.005\nstiffness = [1, 1]\nforce = [\"-fx\", 0]")
    assert text != EX1
    with pytest.raises(graspopt.ScenarioError) as e:
        graspopt.loads(text)
    assert isinstance(e.value, ValueError)
    msg = str(e.value)
    assert msg.startswith("<string>: "), msg
    assert "finger[1].tip_radius" in msg and "-0.005" in msg, msg


def test_scenario_error_of_a_file_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(EX1.replace('name = "f1"', 'name = "f1"\ncolour = "red"'))
    with pytest.raises(graspopt.ScenarioError) as e:
        graspopt.load(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}: "), msg
    assert "colour" in msg, msg


def test_a_file_that_is_not_utf8_is_a_scenario_error(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'name = "ex1"\ndescription = "caf\xe9"\n')
    with pytest.raises(graspopt.ScenarioError, match=r"line 2: not UTF-8 text \(byte 31"):
        graspopt.load(path)


def test_an_endless_file_is_refused_at_256_mib():
    with pytest.raises(graspopt.ScenarioError, match=r"^/dev/zero: the file is larger than 256 MiB"):
        graspopt.load("/dev/zero")


def test_toml_syntax_error_is_a_scenario_error():
    with pytest.raises(graspopt.ScenarioError, match=r"^<string>: "):
        graspopt.loads("name = \n")


def test_missing_file_is_an_os_error(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(FileNotFoundError) as e:
        graspopt.load(missing)
    assert isinstance(e.value, OSError)
    assert e.value.filename == str(missing)
    with pytest.raises(OSError):
        graspopt.load(tmp_path)  # a folder


def test_load_takes_str_and_pathlike(tmp_path):
    path = tmp_path / "ex1_grid.toml"
    path.write_text(EX1)
    assert graspopt.load(str(path)).size == 20
    assert graspopt.load(path).size == 20


def test_warnings_are_user_warnings():
    text = EX1.replace("[sweep]\n", "[sweep]\nunused = { from = 0, to = 1, steps = 2 }\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = graspopt.loads(text)
    assert s.size == 40
    assert any(issubclass(w.category, UserWarning) and "unused" in str(w.message)
               and str(w.message).startswith("<string>: ") for w in caught), caught


def test_analyze_carries_index_and_point(ex1):
    r = ex1.analyze()
    assert r["index"] == 0 and r["point"] == {"fx": 1.0, "kappa": -100.0}
    r = ex1.analyze(7)
    assert r["index"] == 7 and r["point"] == {"fx": 2.0, "kappa": 100.0}
    assert ex1.analyze(np.int64(7)) == r
    assert "verify" not in r and "detail" not in r
    v = ex1.analyze(7, verify=True)
    assert v["verify"]["max_rel_diff"] < 1e-9
    assert "detail" in ex1.analyze(7, detail=True)


def test_analyze_flags_take_truth_values(ex1):
    # Python's own flags take 1 or numpy.True_ as well as True.
    assert ex1.analyze(7, verify=1) == ex1.analyze(7, verify=True)
    assert ex1.analyze(7, verify=np.True_)["verify"]["max_rel_diff"] < 1e-9
    assert ex1.analyze(7, verify=0, detail=np.False_) == ex1.analyze(7)
    assert "detail" in ex1.analyze(7, detail=1)
    with pytest.raises(ValueError, match="ambiguous"):
        ex1.analyze(7, verify=np.array([True, False]))


def test_analyze_index_outside_the_grid(ex1):
    for bad in (20, -1, 2**70, -(2**70)):
        # The CLI's words: the grid of 20 points has the indices 0..=19.
        with pytest.raises(IndexError, match=r"outside the grid, which has 20 point\(s\): indices 0\.\.=19$"):
            ex1.analyze(bad)
    with pytest.raises(TypeError):
        ex1.analyze(1.5)


def test_evaluate_keeps_order_and_duplicates(ex1):
    t = pa.table(ex1.evaluate([5, 3, 5, np.int64(7), True]))
    assert t.column("index").to_pylist() == [5, 3, 5, 7, 1]
    full = pa.table(ex1.sweep())
    for k, i in enumerate([5, 3, 5, 7, 1]):
        assert t.slice(k, 1).equals(full.slice(i, 1))
    t = pa.table(ex1.evaluate(range(20)))
    assert t.equals(full)
    t = pa.table(ex1.evaluate(np.arange(19, -1, -1)))
    assert t.column("index").to_pylist() == list(range(19, -1, -1))


def test_a_high_friction_point_alone_equals_its_sweep_row():
    # max_margin with friction from 1e3 to 1e9 and 0-3 kg held (a new user's report): every
    # point alone (evaluate, analyze) equals its row of the sweep and is ok. Before the friction
    # rows were scaled, evaluate([1]) of the first two points gave solver_failed where the sweep
    # gave ok.
    text = (
        EX1.replace('name = "ex1_grid"', 'name = "high_friction"')
        .replace(
            'fx = { from = 1, to = 4, steps = 4 }\nkappa = { from = -100, to = 300, steps = 5 }',
            "mu = { values = [1e5, 1e7, 1e3, 3e6, 1e8, 1e9] }\nm = { values = [0, 1, 3] }",
        )
        .replace('curvature = "kappa"', 'curvature = 100\nfriction = "mu"')
        .replace('force = ["fx", 0]\n', "")
        .replace('force = ["-fx", 0]\n', "")
        + '\n[object]\nmass = "m"\ninertia = 1e-4\n\n'
        + '[forces]\nassign = "max_margin"\ngrip = 1\nlimit = 50\n'
    )
    s = graspopt.loads(text)
    full = pa.table(s.sweep())
    assert full.column("status").to_pylist() == ["ok"] * 18
    for i in range(18):
        assert pa.table(s.evaluate([i])).equals(full.slice(i, 1)), i
        assert s.analyze(i)["status"] == "ok", i
    backwards = pa.table(s.evaluate(range(17, -1, -1)))
    assert backwards.equals(pa.concat_tables([full.slice(i, 1) for i in range(17, -1, -1)]))


def test_a_table_larger_than_the_memory_is_a_memory_error():
    # In a child limited to 2 GiB of address space: sweep() of 10^8 points and evaluate() of
    # 3·10^7 indices ask for tables of 37 and 11 GiB. Both raise MemoryError at once, before
    # any point is evaluated; before, the process aborted when an allocation failed partway.
    text = EX1.replace(
        'fx = { from = 1, to = 4, steps = 4 }\nkappa = { from = -100, to = 300, steps = 5 }',
        "fx = { from = 1, to = 4, steps = 10000 }\nkappa = { from = -100, to = 300, steps = 10000 }",
    )
    code = f"""
import resource, graspopt
resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
s = graspopt.loads({text!r})
for call in (lambda: s.sweep(), lambda: s.evaluate(range(3 * 10**7))):
    try:
        call()
        print("no error")
    except MemoryError as e:
        print("MemoryError:", e)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert len(lines) == 2, out.stdout
    assert re.fullmatch(
        r"MemoryError: sweep: the table of 100000000 rows needs at least 3\d\.\d{3} GiB, which "
        r"cannot be allocated; take part of it .*",
        lines[0],
    ), lines[0]
    assert lines[1].startswith("MemoryError: evaluate: the table of 30000000 rows"), lines[1]


def test_evaluate_empty_is_a_zero_row_table(ex1):
    t = ex1.evaluate([])
    assert len(t) == 0
    tab = pa.table(t)
    assert tab.num_rows == 0 and tab.column_names == ex1.columns
    assert tab.schema == pa.table(ex1.sweep()).schema


def test_evaluate_index_errors(ex1):
    with pytest.raises(IndexError, match="-1"):
        ex1.evaluate([0, -1])
    with pytest.raises(IndexError, match=r"^index 20 is outside the grid, which has 20 point\(s\): indices 0\.\.=19$"):
        ex1.evaluate([20])
    with pytest.raises(IndexError):
        ex1.evaluate([2**64])
    with pytest.raises(TypeError):
        ex1.evaluate([0.5])
    with pytest.raises(TypeError):
        ex1.evaluate(3)


def test_sweep_types_and_nulls(ex1):
    t = ex1.sweep()
    assert len(t) == 20
    assert t.column_names == ex1.columns
    tab = pa.table(t)
    s = tab.schema
    assert s.field("index").type == pa.int64()
    assert s.field("fx").type == pa.float64()
    assert s.field("status").type == pa.string()
    assert s.field("stable").type == pa.bool_()
    assert s.field("f1_ok").type == pa.bool_()
    assert all(f.nullable for f in s)
    # rolling contacts have no U_aa: all null
    assert tab.column("f1_u_aa").null_count == 20
    assert tab.column("index").to_pylist() == list(range(20))


def test_sweep_is_the_same_for_any_thread_count_and_shards(ex1):
    one = pa.table(ex1.sweep(threads=1))
    assert pa.table(ex1.sweep(threads=2)).equals(one)
    parts = [pa.table(ex1.sweep(shard=f"{k}/3")) for k in range(3)]
    assert [p.num_rows for p in parts] == [6, 7, 7]
    assert pa.concat_tables(parts).equals(one)
    # more shards than points: empty shards keep the schema
    empty = pa.table(ex1.sweep(shard="0/40"))
    assert empty.num_rows == 0 and empty.schema == one.schema


def test_sweep_arguments(ex1):
    for bad in ("3/3", "1", "a/b", "-1/2"):
        with pytest.raises(ValueError, match="shard"):
            ex1.sweep(shard=bad)
    with pytest.raises(ValueError, match="threads"):
        ex1.sweep(threads=0)
    with pytest.raises(ValueError, match="at most 1024"):
        ex1.sweep(threads=100000)
    # Below 1 or past 64 bits: ValueError too (a negative count was an OverflowError).
    for bad in (-1, np.int64(-1), -(2**70)):
        with pytest.raises(ValueError, match="at least 1"):
            ex1.sweep(threads=bad)
    for bad in (2**64, 2**70):
        with pytest.raises(ValueError, match="at most 1024"):
            ex1.sweep(threads=bad)
    with pytest.raises(TypeError):
        ex1.sweep(threads=1.5)
    assert pa.table(ex1.sweep(threads=np.int64(1))).equals(pa.table(ex1.sweep()))


def test_best_without_select_is_a_value_error(ex1):
    with pytest.raises(ValueError, match=r"\[select\]"):
        ex1.best()


def test_best_of_a_select(ex1):
    s = graspopt.loads(EX1 + "\n[select]\ntop = 3\n")
    best = pa.table(s.best())
    # the sweep's columns between rank and on_border, which names the variables at a grid end
    assert best.column_names == ["rank"] + s.columns + ["on_border"]
    assert best.schema.field("on_border").type == pa.string()
    assert best.column("rank").to_pylist() == [1, 2, 3]
    assert best.schema.field("rank").type == pa.int64()
    assert best.schema.field("index").type == pa.int64()
    full = pa.table(s.sweep())
    ok = full.filter(pa.compute.equal(full.column("status"), "ok"))
    want = sorted(zip(ok.column("weighted_lambda_min").to_pylist(),
                      [-i for i in ok.column("index").to_pylist()]), reverse=True)[:3]
    assert best.column("index").to_pylist() == [-i for _, i in want]
    for k, i in enumerate(best.column("index").to_pylist()):
        assert best.drop_columns(["rank", "on_border"]).slice(k, 1).equals(full.slice(i, 1))


def test_table_exports_many_times_without_copies(ex1):
    t = ex1.sweep()
    a, b = pa.table(t), pa.table(t)
    assert a.equals(b)
    k = t.column_names.index("lambda_min")
    # the same values buffer both times: the export shares Rust's memory
    addr = [x.column(k).chunks[0].buffers()[1].address for x in (a, b)]
    assert addr[0] == addr[1]
    assert "20 rows" in repr(t)


def test_requested_schema(ex1):
    t = ex1.sweep()
    own = pa.table(t).schema
    assert pa.table(t, schema=own).equals(pa.table(t))
    other = pa.schema([pa.field("index", pa.int32())])
    with pytest.raises(ValueError, match="requested_schema"):
        t.__arrow_c_stream__(other.__arrow_c_schema__())
    with pytest.raises(ValueError):
        pa.table(t, schema=own.remove(1))
    # a capsule of another kind is refused too
    with pytest.raises(ValueError):
        t.__arrow_c_stream__(t.__arrow_c_stream__())
    assert pa.schema(t) == own


def test_to_arrow_is_pyarrows_table_without_importing_pandas(ex1):
    t = ex1.sweep()
    got = t.to_arrow()
    assert type(got) is pa.Table and got.equals(pa.table(t))
    assert got.schema.metadata == pa.table(t).schema.metadata
    assert ex1.evaluate([]).to_arrow().num_rows == 0
    # In a fresh interpreter: pandas is installed here (the next test uses it), yet to_arrow
    # leaves it alone, where pyarrow.table() would import it.
    pytest.importorskip("pandas")
    code = (
        "import sys, graspopt; "
        f"t = graspopt.loads({EX1!r}).evaluate([3, 1, 3]).to_arrow(); "
        "print(type(t).__name__, t.num_rows, t.column('index').to_pylist(), 'pandas' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "Table 3 [3, 1, 3] False", out.stdout + out.stderr


def test_pandas_and_polars(ex1):
    t = ex1.sweep()
    df = t.to_pandas()
    assert list(df.columns) == ex1.columns and len(df) == 20
    assert df["fx"].tolist() == pa.table(t).column("fx").to_pylist()
    polars = pytest.importorskip("polars")
    pl = polars.DataFrame(t)
    assert pl.columns == ex1.columns and pl.height == 20
    assert pl["lambda_min"].to_list() == pa.table(t).column("lambda_min").to_pylist()
    assert pl.schema["index"] == polars.Int64 and pl.schema["status"] == polars.String
