"""Decision policies: FQL and its baselines behind one interface."""
