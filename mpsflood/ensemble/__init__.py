"""Ensembles: many runs of one scene with drawn or swept config values, and how likely each outcome is.

- :mod:`.spec`: the members (grid points of the sweeps, random draws per member) as ``--set`` overrides;
- :mod:`.run`: the members on dask.distributed (a LocalCluster on this machine, or an existing scheduler);
- :mod:`.stats`: probabilities with Wilson bounds, peak quantiles, ``ensemble.nc``;
- :mod:`.report`: the terminal summary table and the fragility / peak figures.

Dask is imported only in :mod:`.run`, so ``mpsflood run`` and ``--help`` stay light.
"""
