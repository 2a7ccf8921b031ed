"""What the ``fleet`` command runs: the paper's reproduction, sweeps (on local workers or
Ray), fleet runs, training with checkpoints, and greedy evaluation."""
