"""Cheaper reports for the tests whose property is not the figures (what each figure shows
and the formats are tests/test_report.py's and tests/test_spatial_figures.py's): the
command line writes only the figures a test reads, PNG only unless the formats are what
it reads."""

from functools import partial


def fewer_figures(monkeypatch, *stems: str, formats=("png",)) -> None:
    """``nhplan solve --plot`` and ``nhplan compare`` in this test: only the figures
    ``stems`` (none: no figure), in ``formats`` only."""
    import workbench.cli as cli
    from workbench.report import plots
    monkeypatch.setattr(cli, "_formats", lambda args: tuple(formats))
    monkeypatch.setattr(plots, "figures", partial(plots.figures, only=frozenset(stems)))
