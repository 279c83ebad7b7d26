"""The pieces several controllers share: the slot tracker, the approach cap, ORCA's law."""
