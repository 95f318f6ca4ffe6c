"""The paper's study (Gurynenko 2023), recomputed on the simulated bench.

printed.py  what the paper prints (its constants; the raw counts ship as harness/data/paper_reported.csv)
study.py    the study: every table recomputed, the simulations, the comparisons (CSV tables)
figures.py  its figures (PNG)
report.py   report.md, readable on its own

The `paper` verb (harness/verbs/paper.py) runs the study, then the figures, then the report.
"""
