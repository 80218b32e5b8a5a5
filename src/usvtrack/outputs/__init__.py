"""Outputs: figures and the paper's report, drawn from results."""
