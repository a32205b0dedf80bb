"""`ema.simulate` against `ema simulate`."""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import ema
from conftest import run_cli

# Wall-clock figures: the only fields of summary.json that differ between
# two runs of the same arguments.
WALL = {"wall_s", "real_time_factor"}


def same_bits(a: pa.Table, b: pa.Table):
    """Every column of `a` and `b` equal, bit for bit (NaN payloads too)."""
    assert a.schema == b.schema
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        x, y = a.column(name).combine_chunks(), b.column(name).combine_chunks()
        if pa.types.is_floating(x.type):
            xs = x.to_numpy(zero_copy_only=False).view(np.uint64)
            ys = y.to_numpy(zero_copy_only=False).view(np.uint64)
            assert np.array_equal(xs, ys), name
            assert x.null_count == y.null_count == 0, name
        else:
            assert x.equals(y), name


def without_wall(summary):
    s = {k: v for k, v in summary.items() if k not in WALL}
    s["run"] = {k: v for k, v in s["run"].items() if k not in WALL}
    return s


CASES = [
    dict(case="fm3", fidelity="averaged", seed=3, duration=11.0, faults=[]),
    dict(case="normal", fidelity="switching", seed=1, duration=0.6, faults=["open_coil:b@0.3"]),
    dict(case="fm1", fidelity="averaged", seed=0, duration=None, faults=["sensor_bias:rvdt2:0.01@5"]),
]


@pytest.mark.parametrize("kw", CASES, ids=lambda kw: f"{kw['case']}-{kw['fidelity']}")
def test_simulate_gives_the_cli_s_time_series_bit_for_bit(ema_bin, tmp_path, kw):
    args = ["simulate", "--case", kw["case"], "--fidelity", kw["fidelity"], "--seed", kw["seed"]]
    if kw["duration"] is not None:
        args += ["--duration", kw["duration"]]
    for f in kw["faults"]:
        args += ["--fault", f]
    run_cli(ema_bin, *args, "--out", tmp_path / "cli")
    run = ema.simulate(**kw)
    same_bits(pa.table(run.timeseries), pq.read_table(tmp_path / "cli" / "timeseries.parquet"))
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert without_wall(run.summary) == without_wall(cli_summary)


def test_a_dict_configuration_is_the_file_it_is_shaped_like(ema_bin, tmp_path):
    toml = '[plant.supply]\nsource_resistance_ohm = 0.05\n\n[monitor.ilm]\nu_th = 0.003\n'
    (tmp_path / "c.toml").write_text(toml)
    run_cli(
        ema_bin, "simulate", "--config", tmp_path / "c.toml", "--fidelity", "averaged",
        "--duration", "3", "--out", tmp_path / "cli",
    )
    config = {"plant": {"supply": {"source_resistance_ohm": 0.05}}, "monitor": {"ilm": {"u_th": 0.003}}}
    run = ema.simulate(config=config, fidelity="averaged", duration=3.0)
    same_bits(pa.table(run.timeseries), pq.read_table(tmp_path / "cli" / "timeseries.parquet"))
    by_path = ema.simulate(config=tmp_path / "c.toml", fidelity="averaged", duration=3.0)
    assert by_path.summary["config_toml"] == toml
    assert run.summary["configuration"] == by_path.summary["configuration"]


def test_the_time_series_reaches_polars_and_numpy():
    polars = pytest.importorskip("polars")
    run = ema.simulate(case="fm3", fidelity="averaged", duration=11.0)
    df = polars.DataFrame(run.timeseries)
    t = run.timeseries
    assert df.shape == (t.num_rows, len(t.column_names))
    assert np.array_equal(df["ilm_u"].to_numpy(), t.column("ilm_u"), equal_nan=True)
    assert t.column("olm_flag").dtype == np.bool_
    assert isinstance(t.column("isolation"), list)


def test_warnings_are_python_warnings():
    with pytest.warns(UserWarning, match="after the end of the run"):
        run = ema.simulate(faults=["jam@5"], duration=1.0, fidelity="averaged")
    assert len(run.warnings) == 1


def test_the_profile_takes_a_manoeuvre_and_a_file(tmp_path):
    run = ema.simulate(profile="manoeuvre:7", duration=1.0, fidelity="averaged")
    assert run.summary["profile"] == "manoeuvre:7"
    csv = tmp_path / "p.csv"
    csv.write_text("time_s,theta_demand_rad\n0,0\n0.5,0.05\n1,0.05\n")
    run = ema.simulate(profile=csv, fidelity="averaged")
    assert run.summary["duration_s"] == 1.0


def test_runs_and_tables_pickle():
    import pickle

    run = ema.simulate(faults=["jam@0.2"], fidelity="averaged", duration=0.5)
    again = pickle.loads(pickle.dumps(run))
    same_bits(pa.table(again.timeseries), pa.table(run.timeseries))
    assert again.summary == run.summary


def test_ctrl_c_stops_a_run(tmp_path):
    import os
    import signal
    import threading
    import time

    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        ema.simulate(duration=600.0, fidelity="switching")
    assert time.perf_counter() - start < 5.0
    # A run in another thread is stopped too (Ctrl-C stops every run of
    # the process), with a KeyboardInterrupt.
    other = {}

    def background():
        try:
            ema.simulate(duration=600.0, fidelity="switching")
        except BaseException as e:  # noqa: BLE001 - the test looks at it
            other["raised"] = e

    thread = threading.Thread(target=background)
    thread.start()
    time.sleep(0.3)
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        ema.simulate(duration=600.0, fidelity="switching")
    thread.join(timeout=30)
    assert isinstance(other.get("raised"), KeyboardInterrupt), other
    # A campaign stops too, and its output directory is not committed.
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        ema.montecarlo(runs=200, faults="none", out=tmp_path / "mc")
    assert not (tmp_path / "mc" / "runs.csv").exists()
    # Runs started after the interrupt are not affected by it.
    assert ema.simulate(duration=0.5, fidelity="averaged").timeseries.num_rows == 126
