"""FastAPI application: validates requests, stores and serves results, serves the dashboard."""
