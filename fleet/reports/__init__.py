"""What runs are reported as: the paper's tables beside ours, its figures, and the plots of
fleet runs and contention sweeps."""
