"""Campaigns: many randomized headless runs of the stack in the simulator, and a report
people read (summary.md, plots, index.html). `python -m emc.campaign --help`.

Like the entry points, this package is wiring: it chooses the simulator as the IO, so it
may import `sim`; the blocks never do.
"""
