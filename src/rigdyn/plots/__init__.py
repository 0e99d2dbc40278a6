"""Plotting helpers: each draws on a matplotlib Axes from arrays read out of a Dataset."""
