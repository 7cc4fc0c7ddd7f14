"""Talking to a real or simulated vehicle over MAVSDK: connect, upload + verify, fly, report.

Every module here imports MAVSDK lazily or only at call time from `gcs_planner.cli_fly`, so the
planning commands never pay for loading the native MAVSDK library.
"""
