"""Layer 6: multi-objective optimization over the co-simulation (NSGA-II from pymoo).

`spec` reads the optimization config; `evaluation` turns a design vector into objectives and
constraints (one worker's simulators, loaded once); `executors` run evaluations in local worker
processes or on a Dask cluster; `archive` commits every evaluation to SQLite as it finishes;
`driver` runs pymoo's ask/tell loop with a data-only state, hypervolume history and the stopping rule.
"""
