"""wambat: batting an in-flight object to a target with a 2-DOF Barrett WAM.

An implementation of Jia, Gardner and Mu, "Batting an in-flight object to the
target", IJRR 38(4), 2019: planar frictional impact, projectile flight under drag
and Magnus, the WAM arm from its URDF, joint trajectories and their limits, and
image-based estimation of the object's motion.
"""

__version__ = "0.1.0"

from wambat.errors import ConfigError, InputError, WambatError

__all__ = ["ConfigError", "InputError", "WambatError", "__version__"]
