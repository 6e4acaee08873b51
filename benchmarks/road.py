"""Step time of the coupled vehicle on a random road against the flat road (issue 12: within 10 %).

Three VehicleSims in this process, interleaved in batches, straight ahead at 50 mph, 1 ms step:
  flat     the flat road;
  grid     the ISO 8608 class C road's grid (2 km, coherent tracks) with every height 0: the same motion as on
           the flat road, with the gridded surface's bilinear lookups under all 18 tires: the callback's cost of a
           random road;
  random   the class C road itself: the vehicle's response costs more (the leveling valves open, the pneumatic
           network's adaptive solver takes more sub-steps), which is the physics, not the road's evaluation.
Prints, last: grid_over_flat=<median step-time ratio> random_over_flat=<median step-time ratio>
"""
import os
import sys
import time

sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from semiroll.maneuvers.paths import straight  # noqa: E402
from semiroll.pneumatics.units import MPH  # noqa: E402
from semiroll.vehicle.road import FlatRoad, GridRoad  # noqa: E402
from semiroll.vehicle.road_profiles import road as iso_road  # noqa: E402
from semiroll.vehicle.sim import VehicleSim  # noqa: E402


def main(batches=15, steps=1000):
    v = 50 * MPH
    rough = iso_road("C", 2000.0, 1, "coherent")
    zero = GridRoad(rough.x0, rough.dx, rough.y0, rough.dy, 0.0 * rough.z)
    sims = {name: VehicleSim(path=straight(2100.0), speed=v, road=r)
            for name, r in (("flat", FlatRoad()), ("grid", zero), ("random", rough))}
    times = {name: [] for name in sims}
    for sim in sims.values():
        sim.set_speed(v)
        mujoco.mj_step(sim.model, sim.data, 500)          # warm-up
    for _ in range(batches):
        for name, sim in sims.items():
            t = time.perf_counter()
            mujoco.mj_step(sim.model, sim.data, steps)
            times[name].append((time.perf_counter() - t) / steps)
    for name, sim in sims.items():
        if sim.status:
            raise RuntimeError(f"{name} run stopped with status {sim.status}")
    f, g, r = (np.median(times[k]) for k in ("flat", "grid", "random"))
    print(f"flat {f * 1e6:.1f} us/step, zero-height grid {g * 1e6:.1f} us/step, random (ISO 8608 C, coherent) "
          f"{r * 1e6:.1f} us/step")
    print(f"grid_over_flat={g / f:.3f} random_over_flat={r / f:.3f}")


if __name__ == "__main__":
    main()
