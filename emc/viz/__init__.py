"""The two-panel picture behind `emc.visualization` (its public API), split along its seams:

    style.py        the [viz] config as BGR colours, line widths and text metrics
    canvas.py       metres -> pixels for one panel, vectorised drawing, `Mark`s of what was drawn
    trails.py       `Trails`: where the robot really drove, where it believed it was, the fit over time
    layout.py       the scale, side by side or stacked, the size of each band, capped in pixels
    legend.py       each panel's legend, scale bar and map-frame axes
    model_panel.py  the robot's world model (left or top)
    truth_panel.py  the simulator's ground truth (right or bottom), duck-typed: no `sim` import
    frame.py        both panels into one frame, the static parts drawn once and cached
"""
