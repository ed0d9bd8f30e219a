"""CMA-ES (the `cma` package) over fig9a's beta and A_h for the fastest motion (any direction),
each candidate one short run of the shape engine. Run: python python/examples/gait_search.py [EVALS]"""

import math
import sys

import cma

import wormesh

base = wormesh.Gait.preset("fig9a")
limit = math.radians(20.0)  # search A_h in [0, 20 deg], well inside the yaw limit


def speed(x):
    beta, a_h = x[0] * 2 * math.pi, x[1] * limit
    r = wormesh.simulate(base.with_(beta=beta, A_h=a_h), cycles=2)
    return r.speed_mm_s


evaluations = int(sys.argv[1]) if len(sys.argv) > 1 else 60
es = cma.CMAEvolutionStrategy([0.5, 0.25], 0.2, {"bounds": [0, 1], "maxfevals": evaluations,
                                                  "seed": 1, "verbose": -9})
while not es.stop():
    xs = es.ask()
    es.tell(xs, [-speed(x) for x in xs])
best = es.result.xbest
print(f"best: beta = {best[0] * 2:.3f} pi, A_h = {math.degrees(best[1] * limit):.2f} deg: "
      f"{-es.result.fbest:.3f} mm/s after {es.result.evaluations} runs")
