"""Analyses of a run beside its history: the paper's Sec. IV robustness certificate."""
