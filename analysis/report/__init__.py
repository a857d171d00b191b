"""``hsa report``: every quantitative claim of the paper beside ours, with a status and the command
that regenerates ours.  The package by role: :mod:`.claims` reads the claims file, :mod:`.context` holds what
every source shares, :mod:`.sources` one module per domain computing ours, :mod:`.judging` the rules and
statuses, :mod:`.render` the written files.

The claims are typed once, from the paper's LaTeX, in ``paper_figs/claims.toml`` (its header
describes the fields and the rules).  For each claim, the function named by its ``source`` (the
:data:`~.context.SOURCES`, one small function per kind of number, one module of :mod:`.sources` per domain) computes ours from the saved records
in ``paper_figs/data/`` or from the exact tools' Python APIs (``hsa_theory`` counts, verdicts and
the exact solver; ``hsa_full`` design rules, level presets, configs and networks) and returns an
:class:`Ours`; a source that finds no record raises :class:`Missing`, one whose claim needs
something this project lacks raises :class:`NotHere`.  :func:`judge` then decides the status by the
claim's rule, never by a typed verdict:

* ``no run yet``: the records the source reads do not exist (yet);
* ``not reproducible here``: the claim ``needs`` something we lack (a physical robot, the paper's
  hardware), or its source says so; ours is still shown where we have it;
* ``reproduced`` / ``differs``: the claim's rule holds / fails between ours and the paper's value.

:func:`write_report` writes ``REPORT.md``, ``report.html`` (one offline page, the figures of
``paper_figs/out/*.png`` embedded as base64) and ``report.json`` (the rows, with the records and tool
calls each row's numbers come from) atomically into a results folder.  Nothing is cached on disk and
nothing in the output depends on the clock, so the same records give the same files byte for byte.
"""
