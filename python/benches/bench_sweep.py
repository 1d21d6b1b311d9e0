"""Times prsviz.sweep on the 1001 × 1001 grid of the Rust benchmark `sweep_1001x1001/analyse`
(α, β ∈ ±10°, the paper preset at its home height) and prints the median of several runs.

    pip install ./python          # a release build (the default)
    python python/benches/bench_sweep.py  # then compare: cargo bench --bench model -- sweep_1001x1001
"""

import statistics
import sys
import time

import numpy as np

import prsviz


def main(runs: int = 9) -> None:
    mech = prsviz.Mechanism.preset("paper")
    grid = np.linspace(np.radians(-10.0), np.radians(10.0), 1001)
    prsviz.sweep(mech, grid, grid)  # warm-up: thread pool, page faults
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        out = prsviz.sweep(mech, grid, grid)
        times.append(time.perf_counter() - started)
    assert out["ici1"].shape == (1001, 1001)
    print(
        f"prsviz.sweep 1001 x 1001: median {statistics.median(times) * 1e3:.1f} ms "
        f"(min {min(times) * 1e3:.1f}, max {max(times) * 1e3:.1f}; {runs} runs), "
        f"{len(out)} columns of {out['ici1'].size} poses"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 9)
