"""A million ask/tell cycles without growth of the process's memory (bounded in time)."""
import time

import numpy as np

import compctl

CYCLES = 1_000_000
SECONDS = 120.0  # a loaded machine does fewer; the test says how many it did


def rss_kib():
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


def test_ask_tell_cycles_do_not_grow_memory():
    opt = compctl.Optimizer("random-search", lower=-1.0, upper=1.0, dimension=4, seed=1)
    f = None

    def cycle():
        nonlocal f
        X = opt.ask()
        f = np.sum(X * X, axis=1) if f is None or len(f) != len(X) else np.einsum("ij,ij->i", X, X, out=f)
        opt.tell(X, f)

    for _ in range(20_000):  # warm up: allocator pools, numpy caches
        cycle()
    before, start, done = rss_kib(), time.monotonic(), 0
    while done < CYCLES and time.monotonic() - start < SECONDS:
        for _ in range(10_000):
            cycle()
        done += 10_000
    growth = rss_kib() - before
    print(f"{done} ask/tell cycles in {time.monotonic() - start:.1f} s, RSS growth {growth} KiB")
    assert done >= 100_000
    # A leak of one 32-byte object per cycle would be 3 MiB per 100000 cycles.
    assert growth < 1024 + done * 0.002
