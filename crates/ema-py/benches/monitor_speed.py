"""The speed of `ema.monitor` on NumPy arrays: one hour of a 250 Hz log
(900,000 samples), both PTMs; the median of 30 calls, in million samples
per second (per monitor: each PTM processes every sample).

    python crates/ema-py/benches/monitor_speed.py
"""

import statistics
import time

import numpy as np

import ema

N = 900_000
t = np.arange(N) * 0.004
demand = 0.1 * np.sin(2.0 * t)
feedback = 0.99 * demand
supply = np.full(N, 28.0)

ema.monitor(t, demand, feedback, supply)  # warm
times = []
for _ in range(30):
    start = time.perf_counter()
    ema.monitor(t, demand, feedback, supply)
    times.append(time.perf_counter() - start)
median = statistics.median(times)
print(f"ema.monitor, {N} samples, OLM and ILM: median {1e3 * median:.2f} ms a call, "
      f"{N / median / 1e6:.0f} M samples/s per monitor "
      f"(best {N / min(times) / 1e6:.0f}, worst {N / max(times) / 1e6:.0f})")
