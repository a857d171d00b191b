"""What each study computes from saved records, shared by the report (:mod:`analysis.report`) and the study's
script in :mod:`investigations` (which adds the command line, the figure and the tables).  One module per study,
named as its script."""
