"""Stage 4, dynamics: torques from angles, and accelerations from torques.

* :mod:`~gaitlab.dynamics.differentiate`: velocities and accelerations of sampled angles, with
  the filtering real data needs.
* :mod:`~gaitlab.dynamics.inverse`: RNEA torques of every joint, M, V, G (model only).
* :mod:`~gaitlab.dynamics.contact` and :mod:`~gaitlab.dynamics.measured`: inverse dynamics of
  real recordings, with force plates or with the study's ground pivot.
* :mod:`~gaitlab.dynamics.trial`: one recording end to end (read, align, fill gaps, angles,
  torques).
* :mod:`~gaitlab.dynamics.forward`: ABA and the study's M, V, G solve, and the integrators.
"""
