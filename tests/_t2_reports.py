"""Cheaper reports for the tests whose property is not the figures (what each figure shows
and the formats are tests/test_report.py's and tests/test_spatial_figures.py's): the
command line writes PNG only, and only the figures a test reads."""

from functools import partial


def fewer_figures(monkeypatch, *stems: str) -> None:
    """``nhplan solve --plot`` and ``nhplan compare`` in this test: PNG only, and only the
    figures ``stems`` (none: no figure)."""
    import workbench.cli as cli
    from workbench.report import plots
    monkeypatch.setattr(cli, "_formats", lambda args: ("png",))
    monkeypatch.setattr(plots, "figures", partial(plots.figures, only=frozenset(stems)))
