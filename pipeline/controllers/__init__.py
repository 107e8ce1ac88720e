"""Analytic visual servoing laws, the peers the network is compared with (issue 10).

One module a law, all behind the same small interface (:mod:`.interface`): a controller is
built from the reference frame and what its law needs, then ``measure(frame)`` and
``command(measurement)`` at each image of the look-and-move loop.

- :class:`PointIBVS` (:mod:`.ibvs`): point IBVS, ``v = −L̂⁺ (s − s*)``, a velocity command;
- :class:`PointPBVS` (:mod:`.pbvs`): PnP pose relative to the reference image's, a
  displacement command;
- :class:`PhotometricServo` (:mod:`.photometric`): Collewet & Marchand's photometric law, a
  velocity command.

Shared pieces: :mod:`.interaction` (the point interaction matrix), :mod:`.twist` (twist
transformation, screw → move), :mod:`.pnp` (pose from points), :mod:`.point_features`
(dots numbered as the 3-D points).
"""

from pipeline.controllers.ibvs import PointIBVS
from pipeline.controllers.interface import Command, Controller, Measurement
from pipeline.controllers.pbvs import PointPBVS
from pipeline.controllers.photometric import PhotometricServo

__all__ = ["Command", "Controller", "Measurement", "PhotometricServo", "PointIBVS", "PointPBVS"]
