"""Reading `wristpass campaign` records.csv files, for the scripts in this directory (Python standard
library only; the scripts import it from their own directory)."""
import csv


def by_method(paths, methods):
    """The rows of `paths` (records.csv files) for each of `methods`, as {method: {id: row}}; a later file's
    row replaces an earlier one with the same id and method."""
    out = {m: {} for m in methods}
    for path in paths:
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                if r["method"] in out:
                    out[r["method"]][r["id"]] = r
    return out
