"""Simulation: the one compiled loop assembled from components, its results and metrics."""
