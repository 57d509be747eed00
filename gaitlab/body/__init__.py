"""Stage 1, the body model: segment tables → a person's body → the chain → URDF → Pinocchio.

* :mod:`~gaitlab.body.segments`: published anthropometric tables (one file each).
* :mod:`~gaitlab.body.anthropometry`: :func:`build_body` scales a table to a body mass and
  height (:class:`Body`, :class:`Segment`, :class:`PointMass`).
* :mod:`~gaitlab.body.chain`: the body as a kinematic chain rooted at the stance foot.
* :mod:`~gaitlab.body.urdf`: the chain as URDF (yourdfpy).
* :mod:`~gaitlab.body.model`: the URDF loaded into Pinocchio (:class:`GaitModel`, one
  :class:`StanceModel` per stance leg).
"""
