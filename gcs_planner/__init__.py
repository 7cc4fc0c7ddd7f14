"""gcs-planner: coverage-aware UAV mission planning for agricultural monitoring (Hawary & Chipperfield)."""

__version__ = "0.1.0"
