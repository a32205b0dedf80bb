"""Every error a user can cause: the exception type, and the message the
command line prints."""

import numpy as np
import pytest

import ema
from conftest import cli_error


def test_a_bad_key_in_a_dict_is_named():
    with pytest.raises(ValueError, match=r"key `plant\.motor\.bogus`: unknown field `bogus`"):
        ema.simulate(config={"plant": {"motor": {"bogus": 1.0}}}, duration=0.1)
    with pytest.raises(ValueError, match=r"key `plant\.motor\.r_phase_ohm`: invalid type"):
        ema.simulate(config={"plant": {"motor": {"r_phase_ohm": "a"}}}, duration=0.1)
    with pytest.raises(ValueError, match=r"key `monitor\.olm\.u_th`: parameter `u_th` must be positive"):
        ema.monitor([0.0], [0.0], [0.0], [270.0], config={"monitor": {"olm": {"u_th": -1}}})
    with pytest.raises(ValueError, match=r"key `monitor\.bogus`: unknown field"):
        ema.Olm(bogus=1.0)
    with pytest.raises(ValueError, match=r"key `x`: .*`complex` is not a TOML value"):
        ema.simulate(config={"x": 1j})


def test_a_bad_key_in_a_file_gives_the_cli_s_message(ema_bin, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[plant]\nbogus = 1\n")
    message = cli_error(ema_bin, "simulate", "--config", path, "--out", tmp_path / "o")
    assert "unknown field `bogus`" in message
    with pytest.raises(ValueError) as e:
        ema.simulate(config=str(path))
    assert str(e.value) == message


def test_a_bad_fault_spec_gives_the_cli_s_message(ema_bin, tmp_path):
    message = cli_error(ema_bin, "simulate", "--fault", "open_coil:q@1", "--out", tmp_path / "o")
    with pytest.raises(ValueError) as e:
        ema.simulate(faults=["open_coil:q@1"])
    assert str(e.value) == message
    assert message.startswith("--fault: `open_coil:q@1`")


def test_a_missing_file_is_file_not_found(ema_bin, tmp_path):
    missing = tmp_path / "missing.toml"
    message = cli_error(ema_bin, "simulate", "--config", missing, "--out", tmp_path / "o")
    with pytest.raises(FileNotFoundError) as e:
        ema.simulate(config=missing)
    assert str(e.value) == message
    with pytest.raises(FileNotFoundError, match="--profile"):
        ema.simulate(profile=tmp_path / "missing.csv")
    with pytest.raises(FileNotFoundError):
        ema.Olm(config=str(missing))


def test_an_unreadable_path_is_an_os_error(tmp_path):
    with pytest.raises(OSError):
        ema.simulate(config=tmp_path)  # a directory


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match="--case: expected one of normal, fm1"):
        ema.simulate(case="fm9")
    with pytest.raises(ValueError, match="--fidelity"):
        ema.simulate(fidelity="exact")
    with pytest.raises(ValueError, match="--duration"):
        ema.simulate(duration=-1.0)
    with pytest.raises(ValueError, match="--profile manoeuvre:x"):
        ema.simulate(profile="manoeuvre:x")
    with pytest.raises(ValueError, match="--runs"):
        ema.montecarlo(runs=0)
    with pytest.raises(ValueError, match="--shard: expected 1 <= K <= M"):
        ema.montecarlo(runs=1, shard=(3, 2))
    with pytest.raises(ValueError, match="--faults"):
        ema.montecarlo(runs=1, faults="nope")
    with pytest.raises(ValueError, match="--merge: cannot be used with runs="):
        ema.montecarlo(runs=1, merge=["a"])


def test_hostile_dicts_are_refused_short():
    d = {}
    d["monitor"] = d
    with pytest.raises(ValueError, match="nested deeper than 8 levels") as e:
        ema.Olm(config=d)
    assert len(str(e.value)) < 300
    deep = x = {}
    for _ in range(10_000):
        x["a"] = {}
        x = x["a"]
    with pytest.raises(ValueError, match="nested deeper"):
        ema.simulate(config=deep)
    looped = []
    looped.append(looped)
    with pytest.raises(ValueError, match="nested deeper"):
        ema.simulate(config={"monitor": {"lat": looped}})

    class Sneaky:
        def __init__(self, d):
            self.d = d

        def __float__(self):
            self.d["more"] = 1.0
            return 1.0

    # A dict changed while it is read: read as it was (no crash).
    changing = {}
    changing["plant"] = {"motor": {"r_phase_ohm": Sneaky(changing)}}
    run = ema.simulate(config=changing, duration=0.01, fidelity="averaged")
    assert "r_phase_ohm = 1.0" in run.summary["config_toml"]


def test_numpy_numbers_are_the_numbers_they_hold():
    assert ema.Olm(lat=np.int64(50)).lat == 50
    assert ema.Ilm(config={"monitor": {"lat": np.int32(41), "ilm": {"u_th": np.float32(0.003)}}}).lat == 41


def test_whole_numbers_are_checked_and_named():
    with pytest.raises(ValueError, match=r"--seed: expected a whole number from 0 to 18446744073709551615, found -1"):
        ema.simulate(seed=-1)
    with pytest.raises(ValueError, match="--seed"):
        ema.simulate(seed=2**64)
    with pytest.raises(ValueError, match="--runs: expected a whole number"):
        ema.montecarlo(runs=-1)
    with pytest.raises(ValueError, match="--seed"):
        ema.reproduce(seed=-3)
    with pytest.raises(ValueError, match=r"--shard: expected 1 <= K <= M <= 100000, found 1/100001"):
        ema.montecarlo(runs=1, shard=(1, 100_001))
    with pytest.raises(ValueError, match="K in K/M must be a whole number, found ` 1 `"):
        ema.montecarlo(runs=1, shard=" 1 /2")
    with pytest.raises(ValueError, match=r"--shard: expected 1 <= K <= M <= 100000, found 3/2"):
        ema.montecarlo(runs=1, shard=[3, 2])
    with pytest.raises(ValueError, match=r"--shard: expected \(K, M\)"):
        ema.montecarlo(runs=1, shard=(1, 2, 3))


def test_an_empty_out_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match='--out: "": an empty path is no directory'):
        ema.montecarlo(runs=1, faults="none", out="")
    with pytest.raises(ValueError, match="--out"):
        ema.reproduce(out="", fidelity="averaged")
    assert list(tmp_path.iterdir()) == []


def test_a_missing_shard_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="--merge: .*campaign.json: No such file"):
        ema.montecarlo(merge=[tmp_path / "nope"], out=tmp_path / "o")
    with pytest.raises(ValueError, match="a list of directories, found one path"):
        ema.montecarlo(merge=str(tmp_path), out=tmp_path / "o")


def test_keyword_arguments_are_named_as_such():
    with pytest.raises(ValueError, match=r"^Olm: keyword arguments: key `monitor.olm.u_th`"):
        ema.Olm(u_th=-1)
    with pytest.raises(ValueError, match="Ilm: keyword `ilm`: expected a value"):
        ema.Ilm(ilm={"u_th": 0.1})


def test_a_quoted_key_is_named_as_toml_writes_it():
    with pytest.raises(ValueError, match=r'key `monitor."a\\nb"`: unknown field'):
        ema.Olm(config={"monitor": {"a\nb": 1}})


def test_odd_numbers_get_plain_messages():
    with pytest.raises(ValueError, match="--duration: expected a number of seconds, found True"):
        ema.simulate(duration=True)
    with pytest.raises(ValueError, match=r"key `monitor.lat`: not a number"):
        ema.Olm(config={"monitor": {"lat": np.array([5, 6])}})
    with pytest.raises(ValueError, match=r"key `monitor.lat`: the integer is beyond TOML's integers"):
        ema.Olm(config={"monitor": {"lat": 2**70}})
