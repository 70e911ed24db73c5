"""Recording and replay (MCAP): the executive's onboard log and its offline verification."""
