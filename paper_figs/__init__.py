"""One script per figure or table of the paper; each reads saved results only."""
