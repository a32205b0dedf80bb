"""`ema.monitor`, `ema.Olm` and `ema.Ilm` against `ema monitor`."""

import csv

import numpy as np
import pyarrow as pa
import pytest

import ema
from conftest import run_cli

INPUTS = ["time_s", "theta_demand_rad", "theta_feedback_rad", "supply_voltage_v"]

# The log below has three bad samples, which `ema.monitor` warns of (as
# `ema monitor` does); the warning is tested once, below.
pytestmark = pytest.mark.filterwarnings("ignore:ema.monitor. 3 of")


@pytest.fixture(scope="module")
def log():
    """An FM3 run's monitor inputs (MON-lane RVDT as the feedback), with a
    NaN feedback, an infinite demand and a dead supply sample."""
    t = pa.table(ema.simulate(case="fm3", fidelity="averaged", seed=2).timeseries)
    cols = {
        "time_s": t["time_s"].to_numpy(),
        "theta_demand_rad": t["theta_demand_rad"].to_numpy().copy(),
        "theta_feedback_rad": t["theta_rvdt2_rad"].to_numpy().copy(),
        "supply_voltage_v": t["supply_voltage_v"].to_numpy().copy(),
    }
    cols["theta_feedback_rad"][500] = np.nan
    cols["theta_demand_rad"][900] = np.inf
    cols["supply_voltage_v"][1300] = 0.0
    return cols


def write_log(path, cols):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(INPUTS)
        for row in zip(*(cols[c] for c in INPUTS)):
            w.writerow([repr(float(x)) for x in row])


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def same(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def test_monitor_on_arrays_gives_what_the_cli_gives_on_the_csv(ema_bin, tmp_path, log):
    write_log(tmp_path / "log.csv", log)
    run_cli(ema_bin, "monitor", "--input", tmp_path / "log.csv", "--output", tmp_path / "out.csv")
    header, rows = read_csv(tmp_path / "out.csv")
    out = ema.monitor(*(log[c] for c in INPUTS))
    assert list(out) == header
    for j, name in enumerate(header):
        assert same(out[name], [r[j] for r in rows]), name
    assert out["olm_flag"].dtype == np.bool_ and out["olm_count"].dtype == np.uint16
    # The magnet fault is detected (Table 2: the ILM), and the bad samples counted.
    assert out["ilm_flag"][-1]
    assert np.isnan(out["olm_u"][500]) and np.isnan(out["ilm_u"][900])


def test_a_configuration_reaches_the_monitors_as_the_cli_s(ema_bin, tmp_path, log):
    (tmp_path / "c.toml").write_text("[monitor]\nlat = 60\n\n[monitor.ilm]\nu_th = 0.006\n")
    write_log(tmp_path / "log.csv", log)
    run_cli(
        ema_bin, "monitor", "--input", tmp_path / "log.csv", "--output", tmp_path / "out.csv",
        "--config", tmp_path / "c.toml",
    )
    header, rows = read_csv(tmp_path / "out.csv")
    by_dict = ema.monitor(
        *(log[c] for c in INPUTS), config={"monitor": {"lat": 60, "ilm": {"u_th": 0.006}}}
    )
    by_file = ema.monitor(*(log[c] for c in INPUTS), config=str(tmp_path / "c.toml"))
    for j, name in enumerate(header):
        assert same(by_dict[name], [r[j] for r in rows]), name
        assert same(by_file[name], by_dict[name]), name
    assert by_dict["ilm_count"].max() <= 60


@pytest.mark.parametrize("cls, name", [(ema.Olm, "olm"), (ema.Ilm, "ilm")])
def test_the_stateful_monitors_step_as_monitor_runs(log, cls, name):
    out = ema.monitor(*(log[c] for c in INPUTS))
    m = cls()
    assert (m.u_th, m.lat, m.t_m) == ((0.004 if name == "olm" else 0.002), 40, 0.004)
    got = [m.step(d, f, s) for d, f, s in zip(
        log["theta_demand_rad"], log["theta_feedback_rad"], log["supply_voltage_v"]
    )]
    theta, u, count, flag = (np.array(x) for x in zip(*got))
    assert same(theta, out[f"{name}_theta_rad"])
    assert same(u, out[f"{name}_u"])
    assert np.array_equal(count, out[f"{name}_count"])
    assert np.array_equal(flag, out[f"{name}_flag"])
    assert m.count == count[-1] and m.flag == flag[-1]
    assert m.bad_samples == 3
    m.reset()
    assert (m.count, m.flag, m.bad_samples) == (0, False, 0)
    # Keyword arguments and config= set the parameters as a file does.
    assert cls(u_th=0.01, lat=50).u_th == 0.01
    assert cls(config={"monitor": {"lat": 7}}).lat == 7


def test_sequences_are_accepted_and_bad_arrays_named():
    t = [0.0, 0.004, 0.008]
    out = ema.monitor(t, [0.0] * 3, [0.0] * 3, [270.0] * 3)
    assert out["olm_count"].tolist() == [0, 0, 0]
    with pytest.raises(ValueError, match=r"`theta_demand_rad` has 2 samples where `time_s` has 3"):
        ema.monitor(t, [0.0] * 2, [0.0] * 3, [270.0] * 3)
    with pytest.raises(ValueError, match=r"time_s\[2\]: sample spacing 0.008 s"):
        ema.monitor([0.0, 0.004, 0.012], [0.0] * 3, [0.0] * 3, [270.0] * 3)
    with pytest.raises(ValueError, match=r"time_s\[1\]: time does not increase"):
        ema.monitor([0.0, 0.0], [0.0] * 2, [0.0] * 2, [270.0] * 2)
    with pytest.raises(ValueError, match="one-dimensional"):
        ema.monitor(np.zeros((2, 2)), [0.0] * 2, [0.0] * 2, [270.0] * 2)
    with pytest.raises(ValueError, match="`supply_voltage_v`: expected real numbers"):
        ema.monitor(t, [0.0] * 3, [0.0] * 3, ["a", "b", "c"])
    with pytest.raises(ValueError, match="`theta_feedback_rad`: expected real numbers"):
        ema.monitor(t, [0.0] * 3, np.zeros(3, dtype=complex), [270.0] * 3)
    with pytest.raises(ValueError, match="`time_s`: expected real numbers"):
        ema.monitor(np.arange(3).astype("datetime64[ms]"), [0.0] * 3, [0.0] * 3, [270.0] * 3)
    with pytest.raises(ValueError, match="`theta_demand_rad`: expected an array, found None"):
        ema.monitor(t, None, [0.0] * 3, [270.0] * 3)
    with pytest.raises(ValueError, match="one-dimensional array, found 0 dimensions"):
        ema.monitor(0.0, 0.0, 0.0, 270.0)
    with pytest.warns(UserWarning, match="hold no samples"):
        out = ema.monitor([], [], [], [])
    assert len(out["olm_flag"]) == 0


def test_an_interrupt_while_arrays_are_read_is_not_a_value_error():
    class Interrupting:
        def __array__(self, *args, **kwargs):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        ema.monitor(Interrupting(), [0.0], [0.0], [28.0])


def test_a_masked_sample_is_a_bad_sample():
    n = 400
    t = np.arange(n) * 0.004
    zeros = np.zeros(n)
    mask = np.zeros(n, dtype=bool)
    mask[100:] = True
    feedback = np.ma.masked_array(zeros, mask=mask)
    with pytest.warns(UserWarning, match="300 of 400 samples are bad"):
        out = ema.monitor(t, zeros, feedback, np.full(n, 270.0))
    assert out["olm_flag"][-1] and np.isnan(out["olm_u"][150])
    assert not out["olm_flag"][:100].any()
    with pytest.raises(ValueError, match="expected real numbers"):
        ema.monitor(t, zeros, np.ma.masked_array(zeros + 1j, mask=mask), np.full(n, 270.0))
