"""The package gives what the command line gives, on every shipped scenario.

``analyze`` equals ``json.loads`` of the CLI's JSON; ``sweep`` and ``evaluate`` equal the
Parquet file of ``graspopt sweep -o X.parquet``; ``best`` equals the best list it writes.
The CLI binary is found as ``conftest.py`` says.
"""

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

import graspopt

from conftest import SCENARIOS


def ids(paths):
    return [p.stem for p in paths]


@pytest.fixture(scope="module")
def swept(cli, tmp_path_factory):
    """Runs `graspopt sweep -o NAME.parquet` once per scenario: (parquet table, best list path)."""
    out = tmp_path_factory.mktemp("cli")
    cache = {}

    def get(path):
        if path not in cache:
            pq_path = out / f"{path.stem}.parquet"
            cli("sweep", path, "-o", pq_path, "--quiet", "--threads", "2")
            best = out / f"{path.stem}.best.csv"
            cache[path] = (pq.read_table(pq_path), best if best.exists() else None)
        return cache[path]

    return get


def test_every_shipped_scenario_is_covered():
    assert len(SCENARIOS) >= 9


@pytest.mark.parametrize("path", SCENARIOS, ids=ids(SCENARIOS))
def test_analyze_equals_the_cli_json(path, cli_json):
    s = graspopt.load(path)
    last = s.size - 1
    assert s.analyze() == cli_json(path, "--index", "0")
    assert s.analyze(last) == cli_json(path, "--index", last)
    assert s.analyze(last // 2, verify=True, detail=True) == cli_json(
        path, "--index", last // 2, "--verify", "--detail"
    )


@pytest.mark.parametrize("path", SCENARIOS, ids=ids(SCENARIOS))
def test_sweep_equals_the_parquet_output(path, swept):
    s = graspopt.load(path)
    want, _ = swept(path)
    got = pa.table(s.sweep(threads=2))
    assert got.schema == want.schema.remove_metadata()
    assert got.column_names == s.columns
    assert got.equals(want), path
    # bit for bit, negative zeros and NaN payloads included: compare the raw doubles
    for name in got.column_names:
        a, b = got.column(name).combine_chunks(), want.column(name).combine_chunks()
        if pa.types.is_floating(a.type):
            assert a.is_null().equals(b.is_null()), name
            av = a.fill_null(0.0).to_numpy(zero_copy_only=False).view("u8")
            bv = b.fill_null(0.0).to_numpy(zero_copy_only=False).view("u8")
            assert (av == bv).all(), name


@pytest.mark.parametrize("path", SCENARIOS, ids=ids(SCENARIOS))
def test_the_parquet_tables_schema_carries_the_graspopt_keys(path, swept):
    want, _ = swept(path)
    meta = want.schema.metadata
    assert meta[b"graspopt.version"].decode() == graspopt.__version__
    assert meta[b"graspopt.scenario"] == path.read_bytes()
    assert b"graspopt.shard" not in meta


@pytest.mark.parametrize("path", SCENARIOS, ids=ids(SCENARIOS))
def test_evaluate_equals_the_parquet_rows(path, swept):
    s = graspopt.load(path)
    want, _ = swept(path)
    picks = sorted({0, s.size - 1, s.size // 3, s.size // 2}, reverse=True)
    picks = picks + picks[:1]
    got = pa.table(s.evaluate(picks))
    rows = pa.concat_tables([want.slice(i, 1) for i in picks])
    assert got.equals(rows.replace_schema_metadata(None))


@pytest.mark.parametrize("path", SCENARIOS, ids=ids(SCENARIOS))
def test_best_equals_the_best_list(path, swept):
    s = graspopt.load(path)
    _, best_csv = swept(path)
    text = path.read_text()
    if "[select]" not in text:
        assert best_csv is None
        with pytest.raises(ValueError):
            s.best()
        return
    got = pa.table(s.best(threads=2))
    want = pacsv.read_csv(
        best_csv,
        convert_options=pacsv.ConvertOptions(
            column_types=got.schema,
            strings_can_be_null=True,
            true_values=["true"],
            false_values=["false"],
        ),
    )
    assert got.column_names == want.column_names
    assert got.equals(want), path
    assert got.schema.field("rank").type == pa.int64()
    assert got.column("rank").to_pylist() == list(range(1, got.num_rows + 1))
    if "refine = true" in text:
        assert got.schema.field("refined").type == pa.bool_()
    # the best list's rows that refinement did not move are rows of the sweep
    full = pa.table(s.sweep())
    moved = got.column("refined").to_pylist() if "refined" in got.column_names else [False] * got.num_rows
    for k, i in enumerate(got.column("index").to_pylist()):
        if not moved[k]:
            row = got.slice(k, 1).drop_columns([c for c in ("rank", "refined", "on_border", "steps_to_better") if c in got.column_names])
            assert row.equals(full.slice(i, 1)), (path, k)


def test_scenario_errors_have_the_cli_message(cli, tmp_path):
    path = tmp_path / "bad.toml"
    good = SCENARIOS[0].read_text()
    path.write_text(good.replace("[[finger]]", "[[finger]]\nbogus_key = 1", 1))
    done = cli("check", path, check=False)
    assert done.returncode == 2
    with pytest.raises(graspopt.ScenarioError) as e:
        graspopt.load(path)
    assert done.stderr.strip() == f"error: {e.value}"
    with pytest.raises(graspopt.ScenarioError) as e2:
        graspopt.loads(path.read_text())
    assert str(e2.value) == str(e.value).replace(str(path), "<string>", 1)
