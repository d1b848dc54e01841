"""A plan as uPlot charts: the series, two plans overlaid, and the stack of charts in a folder."""
