"""Bring-up of the COSMOS controller on the simulated PUMA 560."""
