"""Identification of the paper's 7-state model (Eq. 26) from any JSBSim aircraft: trim, small perturbations
of the state and the controls about it, a fit over several step sizes, a flight-condition file with its
provenance. It drives JSBSim, so it sits above `plants` (and below `scenario`)."""
