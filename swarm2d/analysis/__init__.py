"""Post-evaluation analysis: the numbers behind the thesis's chapter 5 figures, and the report writing them.

    tables.py    experiments, task orders, per-tick bands, one table per figure, CSV I/O (pure functions)
    pca.py       principal components of the firing rates (Fig. 5.7 / 5.14)
    summary.py   the headline numbers (SummaryRow, Summary)
    report.py    analyze(): every figure (drawn by swarm2d.plots), its CSV, summary.csv and index.md

``from swarm2d.analysis.report import analyze`` (docs/analysis.md).
"""
