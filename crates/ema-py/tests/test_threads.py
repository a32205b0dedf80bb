"""The GIL is released while the actuator is simulated."""

import threading
import time

import ema


def one():
    ema.simulate(faults=["open_coil:a@5"], fidelity="switching", duration=20.0)


def timed(f):
    start = time.perf_counter()
    f()
    return time.perf_counter() - start


def two():
    threads = [threading.Thread(target=one) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def test_two_threads_simulate_in_parallel():
    one()  # warm
    # The best of three of each: a busy machine slows some of them.
    t1 = min(timed(one) for _ in range(3))
    t2 = min(timed(two) for _ in range(3))
    assert t2 < 1.6 * t1, f"two threads {t2:.3f} s, one {t1:.3f} s"
