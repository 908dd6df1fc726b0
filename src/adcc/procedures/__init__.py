"""What the builder runs on the plant before a run, on the drives' side or the simulator's.

* :mod:`adcc.procedures.identification`: each drive measures the inertia it moves and the
  torque it holds (pulse tests on the locked arm, run on the scenario's engine).
* :mod:`adcc.procedures.coupling`: the simulator's check of (S8)/(S3) at the planned postures,
  with the plant's mass matrix (never seen by a controller).
"""
