"""dualrotor: condition-monitoring simulator for two-spool rotor systems."""

__version__ = "0.1.0"
