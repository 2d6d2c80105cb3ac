"""Pick & place station (SPEC §1, §4): moves, interception, belt control, shift simulation.

* :mod:`.moves` — septic joint-space moves, minimum time under motor torque bounds,
  velocity-matched tracking states.
* :mod:`.intercept` — the earliest feasible grasp of a reject on belt 1.
* :mod:`.scenario` — the scenario TOML (docs/pickplace.md).
* :mod:`.station` — the event-driven simulation of a shift and the highest
  sustained reject rate.
"""
