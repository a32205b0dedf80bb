"""`ema.montecarlo` and `ema.reproduce` against the command line, the
shards of a campaign on a Dask cluster, and the examples."""

import importlib
import pathlib
import sys

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import ema
from conftest import ROOT, run_cli

EXAMPLES = ROOT / "examples" / "python"


def load_example(name):
    """The example `name`, importable by name (as Dask's workers import
    the functions they are sent)."""
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    return importlib.import_module(name)


def test_montecarlo_gives_the_cli_s_records(ema_bin, tmp_path):
    run_cli(ema_bin, "montecarlo", "--runs", 3, "--seed", 5, "--faults", "jam,supply",
            "--out", tmp_path / "cli")
    mc = ema.montecarlo(runs=3, seed=5, faults=["jam", "supply"], out=tmp_path / "py")
    for name in ["runs.csv", "summary.csv", "roc.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert pa.table(mc.runs).equals(pq.read_table(tmp_path / "cli" / "runs.parquet"))
    s = pa.table(mc.summary)
    assert s.num_rows > 0 and "probability" in s.column_names
    assert mc.ran == 9
    assert mc.missed == sum(1 for r in pa.table(mc.runs)["met"].to_pylist() if not r)
    none = ema.montecarlo(runs=2, faults=[], out=tmp_path / "none")
    assert set(pa.table(none.runs)["class"].to_pylist()) == {"none"}
    assert pa.table(none.summary).schema.field("latency_p50_s").type == pa.float64()
    assert pa.table(none.summary).schema.field("runs").type == pa.int64()
    # One schema whatever the values: the two summaries concatenate.
    assert pa.concat_tables([pa.table(none.summary), s]).num_rows == s.num_rows + pa.table(none.summary).num_rows
    # A shard without runs has the columns of one with runs.
    empty = ema.montecarlo(runs=1, faults=[], out=tmp_path / "empty", shard=(1, 2))
    assert pa.table(empty.runs).num_rows == 0
    assert pa.table(empty.runs).schema == pa.table(mc.runs).schema
    import pickle
    again = pickle.loads(pickle.dumps(mc))
    assert pa.table(again.runs).equals(pa.table(mc.runs)) and again.missed == mc.missed
    # Resumed (a finished campaign keeps no batches: it runs again), the
    # same tables.
    again = ema.montecarlo(runs=3, seed=5, faults="jam,supply", out=tmp_path / "py", resume=True)
    assert pa.table(again.runs).equals(pa.table(mc.runs))


def test_reproduce_gives_the_cli_s_table2(ema_bin, tmp_path):
    run_cli(ema_bin, "reproduce", "--fidelity", "averaged", "--out", tmp_path / "cli")
    r = ema.reproduce(out=tmp_path / "py", fidelity="averaged")
    for name in ["table2.csv", "table2_per_volt.csv", "fault_matrix.csv", "table1.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    t = pa.table(r)  # the result is Table 2 itself
    assert t.equals(pa.table(r.table2))
    assert t.num_rows == len((tmp_path / "cli" / "table2.csv").read_text().splitlines()) - 1
    assert pa.table(r.fault_matrix).num_rows == 57
    assert pathlib.Path(r.report).name == "report.html"


def test_the_dask_example_merges_to_the_single_run(tmp_path):
    pytest.importorskip("distributed")
    example = load_example("dask_montecarlo")
    merged = example.main(runs=4, shards=3, seed=2, faults="jam", work=tmp_path / "work",
                          timeout=300)
    single = ema.montecarlo(runs=4, seed=2, faults="jam", out=tmp_path / "single")
    for name in ["runs.csv", "summary.csv", "roc.csv"]:
        assert (pathlib.Path(merged.out) / name).read_bytes() == \
            (pathlib.Path(single.out) / name).read_bytes(), name
    assert pa.table(merged.runs).equals(pa.table(single.runs))


def test_the_fm3_example_saves_its_figure(tmp_path):
    pytest.importorskip("matplotlib")
    example = load_example("fm3_ilm_residual")
    out, flag_s = example.main(str(tmp_path / "fm3.png"), fidelity="averaged")
    data = pathlib.Path(out).read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 10_000
    assert flag_s is not None and flag_s > 10.4
