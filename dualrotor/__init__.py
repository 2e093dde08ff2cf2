"""dualrotor: condition-monitoring simulator for two-spool rotor systems."""

from sim_core import VERSION as __version__  # noqa: F401  (one release number)
