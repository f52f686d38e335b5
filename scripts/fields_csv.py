"""The numeric CSV files basalt writes (fields.csv, fields_stress.csv, fields_mean.csv, ...):
comment lines start with '#', then a header row, then numbers. Shared by the scripts that read them."""
import csv


def read_rows(path):
    """Every data row of the file as a dict of floats keyed by the header."""
    with open(path) as f:
        rows = list(csv.reader(line for line in f if not line.startswith("#")))
    return [dict(zip(rows[0], map(float, r))) for r in rows[1:]]
