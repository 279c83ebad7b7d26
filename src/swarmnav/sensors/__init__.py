"""What a drone senses: its range beams and the neighbour channel (one module each)."""
