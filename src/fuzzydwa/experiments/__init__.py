"""Experiments: single runs, the paper's comparison, reports."""
