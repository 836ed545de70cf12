"""What the plotting scripts share: the headless matplotlib backend, reading a CSV into columns,
saving a figure."""
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (re-exported: `from plotting import plt`)


def read_columns(path):
    """The CSV at `path` as {column: [values]}: floats where every value of a column parses as a
    number, the strings otherwise."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no data rows")
    columns = {}
    for key in rows[0]:
        try:
            columns[key] = [float(r[key]) for r in rows]
        except ValueError:
            columns[key] = [r[key] for r in rows]
    return columns


def save(fig, path, dpi=110):
    """Writes `fig` to `path` and frees it."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
