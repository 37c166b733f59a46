"""Smoothed particle hydrodynamics: density-contrast SPH (Solenthaler & Pajarola 2008)
with the standard formulations as baselines."""
