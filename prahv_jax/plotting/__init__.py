"""Plotting: matplotlib figures (Agg backend, PNG)."""
