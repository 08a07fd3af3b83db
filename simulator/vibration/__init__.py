"""Engine-block vibration: the synthesised structure and maskers, synthesis, envelope
analysis, the named features, and condition monitoring (one cycle -> features)."""
