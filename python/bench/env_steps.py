"""Bench: MeshEnv steps per second on the shape engine (one step = one 4 s cycle of
fig9a, the gait kept, so its body model is built once). Pin it to one core:

    taskset -c 0 python python/bench/env_steps.py [STEPS]
"""

import sys
import time

import wormesh.gym

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
env = wormesh.gym.MeshEnv(gait="fig9a", engine="shape", max_cycles=steps)
obs, _ = env.reset(seed=0)
keep = obs[7:].copy()
env.step(keep)  # the first cycle builds nothing more, but warms the caches
start = time.perf_counter()
for _ in range(steps - 1):
    obs, _, _, truncated, _ = env.step(keep)
elapsed = time.perf_counter() - start
print(f"{(steps - 1) / elapsed:.0f} steps/s ({1e3 * elapsed / (steps - 1):.3f} ms a 4 s cycle of "
      f"fig9a, {env.period:.0f} s; reset with its body model: see below)")
start = time.perf_counter()
for _ in range(5):
    env.reset(seed=0)
print(f"reset: {1e3 * (time.perf_counter() - start) / 5:.1f} ms")
