"""Stage 6, synthesis: walks integrated from a normal torque sequence under a load.

* :mod:`~gaitlab.synthesis.normal_gait`: the built-in normal gait (a Fourier fit, labelled so).
* :mod:`~gaitlab.synthesis.reference`: a reference gait with its torques, from that gait or
  from measured cycles.
* :mod:`~gaitlab.synthesis.tracking`: the PD gains that keep a simulated walk near it.
* :mod:`~gaitlab.synthesis.stance_switch`: heel strike and the re-rooting at the new stance foot.
* :mod:`~gaitlab.synthesis.stepping` and its compiled twin
  :mod:`~gaitlab.synthesis.stepping_compiled` (with ``stepping_compiled.cpp``): one single-support
  phase, integrated.
* :mod:`~gaitlab.synthesis.walk`: :func:`synthesize`, phase after phase.
* :mod:`~gaitlab.synthesis.cohort`: many subjects and conditions.
"""
