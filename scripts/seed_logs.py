"""The per-seed logs of a run directory, for the results scripts (lever_table.py,
shaped_table.py): `seed_N/episodes.csv` and `seed_N/evals.csv` as lists of rows."""
import csv
import os


def seed_logs(run):
    """(seed, episode rows, evaluation rows) per seed directory of `run` that has episodes."""
    for name in sorted(os.listdir(run)):
        d = os.path.join(run, name)
        if not (name.startswith("seed_") and os.path.isdir(d)):
            continue
        eps = list(csv.DictReader(open(os.path.join(d, "episodes.csv"))))
        evs = list(csv.DictReader(open(os.path.join(d, "evals.csv"))))
        if eps:
            yield name[5:], eps, evs
