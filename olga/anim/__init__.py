"""Parameter values over time: tracks, trajectories, clocks and the mixer."""
