"""The service layer between the API (``app``) and the workers (``worker``): settings, the
store, submission within the service limits, the task dispatcher, recovery, read models
(sweep, study and diagnosis state) and the ingest of measured files.  It imports ``sim_core``
and never ``app``, ``worker`` or ``dualrotor``."""
