"""What a run measures, folded every step, and the formed-and-flying window of a run."""
