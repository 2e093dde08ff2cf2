"""Celery tasks that run simulations, sweeps and studies on ``sim_core``."""
