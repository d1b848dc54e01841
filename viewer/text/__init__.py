"""A plan in words, no GUI: the summary, its risk and safety rows, the status line."""
