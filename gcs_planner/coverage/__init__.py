"""Coverage Planner: relocating unreachable checkpoints and the coverage / length trade-off."""
