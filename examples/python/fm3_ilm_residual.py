"""FM3 (the magnet degraded to 60 % at 10.4 s): the ILM's residual against
its threshold, saved as a PNG. The flag does not engage the fail-safe mode
(as Table 2 measures the PTMs), so the residual shows the degraded actuator
tracking on.

    python examples/python/fm3_ilm_residual.py [OUT.png] [--fidelity averaged]
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import pyarrow as pa

import ema


def main(out="fm3_ilm_residual.png", fidelity="switching"):
    run = ema.simulate(case="fm3", fidelity=fidelity, no_fail_safe=True)
    t = pa.table(run.timeseries)
    u_th = run.summary["configuration"]["monitor"]["ilm"]["u_th"]
    flag_s = run.summary["first_flag"]["ilm_s"]

    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t["time_s"].to_numpy(), t["ilm_u"].to_numpy(), lw=0.8, label="ILM residual u")
    ax.axhline(u_th, color="k", ls="--", lw=0.8, label=f"u_th = {u_th}")
    ax.axvline(10.4, color="tab:red", lw=0.8, label="magnet at 60 % (10.4 s)")
    if flag_s is not None:
        ax.axvline(flag_s, color="tab:green", lw=0.8, label=f"ILM flag at {flag_s:.3f} s")
    ax.set_xlabel("time, s")
    ax.set_yscale("log")
    ax.set_ylim(1e-5, 1e-1)
    ax.set_ylabel("u = |theta_ILM - theta_ML| / theta_sat")
    ax.set_title(f"FM3, {fidelity} fidelity, seed {run.summary['seed']}")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    return out, flag_s


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", default="fm3_ilm_residual.png")
    p.add_argument("--fidelity", choices=["switching", "averaged"], default="switching")
    a = p.parse_args()
    out, flag_s = main(a.out, a.fidelity)
    print(f"wrote {out}; ILM flag at {flag_s} s")
