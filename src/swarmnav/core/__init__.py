"""The simulation core: the records, the world, one step and the run loop, and what a run leaves."""
