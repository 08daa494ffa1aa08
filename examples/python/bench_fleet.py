"""What stepping from Python costs (docs/performance.md, "Python").

    python examples/python/bench_fleet.py

1. The overhead of one `Fleet.step` call: `paper/fig5` (5 followers,
   h = 0.3 s = 30 plant steps) stepped one sample per call, against the
   same samples in one call.
2. 10⁴ agents: `bench/law-b-ring-10000` (h = dt = 0.01 s) for 10 s,
   stepped from Python one sample per call (and one state read every 100),
   against `shoal.run` of the same scenario (Rust's own loop, which also
   records its frames).

Each figure is the best of `REPEATS` (the machine's noise is one-sided).
"""

import time

import shoal

REPEATS = 5


def best(f):
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def per_call():
    calls = 1000

    def one_per_call():
        fleet = shoal.Fleet("paper/fig5")
        for _ in range(calls):
            fleet.step(1)

    def all_in_one():
        fleet = shoal.Fleet("paper/fig5")
        fleet.step(calls)

    a, b = best(one_per_call), best(all_in_one)
    print(f"paper/fig5: {calls} samples, one per call {a * 1e3:.2f} ms, in one call {b * 1e3:.2f} ms: "
          f"{(a - b) / calls * 1e6:.2f} us overhead per call")


def swarm():
    name, duration = "bench/law-b-ring-10000", 10.0
    sc = shoal.load(name, set={"time.duration": duration, "time.record_interval": 1.0})
    samples = round(duration / 0.01)

    def from_python():
        fleet = shoal.Fleet(name, set={"time.duration": duration, "time.record_interval": 1.0})
        for k in range(samples):
            fleet.step(1)
            if k % 100 == 0:
                fleet.state
        assert not fleet.step(1)

    def from_rust():
        sc.run()

    p, r = best(from_python), best(from_rust)
    print(f"{name}, {duration} s ({samples} samples of 10^4 agents): from Python {p:.3f} s, "
          f"shoal.run {r:.3f} s: ratio {p / r:.3f}")


if __name__ == "__main__":
    per_call()
    swarm()
