"""What a person looks at: the figures, the replay page and the animations."""
