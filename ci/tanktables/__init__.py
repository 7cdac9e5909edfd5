"""The tank tables of README.md and docs/tanks.md (§4.1 and §4.2 of Khayyer et al. 2015), for
ci/tables.py.

runs.py   edits of the case files (only what a table varies) and cached runs on 2 ranks
tables.py the tables `table1`, `scheme-study` and `stabilisers`
jets.py   the table `jets` (§4.3 and §4.4 at d0 = 10 mm)
"""
