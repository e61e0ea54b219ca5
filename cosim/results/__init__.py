"""What a run leaves: the results folders and files written atomically (folders.py), Table 2's
indexes (indexes.py) and the table for N controllers (table2.py), the paper's figures
(figures.py) and saved runs read back (saved_runs.py)."""
