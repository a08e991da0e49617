"""Analyses above the sim: the paper's figures, cached sweeps and the fidelity study."""
