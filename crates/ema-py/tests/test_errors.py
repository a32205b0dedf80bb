"""Every error a user can cause: the exception type, and the message the
command line prints."""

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
