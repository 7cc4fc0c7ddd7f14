"""Path Planner: obstacle-aware legs between checkpoints (grid A* + smoothing, or exact visibility graph)."""
