"""Virtual laboratory tests: what the platens do, and the loop that drives the solver."""
