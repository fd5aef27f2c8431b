"""Figures and comparison reports: results in, matplotlib figures and HTML/Markdown out."""
