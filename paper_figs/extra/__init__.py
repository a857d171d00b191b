"""Our supplementary figures and tables (not in the paper): action counts against precision, the 6-DoF learning
curves, the table of every upright run.  Each reads saved records only, or none (the action counts come from the
design rules); generated files go to ``paper_figs/out/`` (:data:`paper_figs.OUT`)."""
