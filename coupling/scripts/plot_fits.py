#!/usr/bin/env python3
"""One PNG per law from the CSV tables `basalt fit` writes (kind,x,y,y_err; kind = data | fit)."""
import argparse
import csv
import os
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LABELS = {
    "alpha": (r"$\dot\gamma d/\sqrt{gd}$", r"$\sqrt{T/gd}$"),
    "mu_I": (r"$I$", r"$\mu$"),
    "phi_I_linear": (r"$I$", r"$\phi$"),
    "phi_I_cubic": (r"$I$", r"$\phi$"),
    "slip_flat": (r"$\tan\theta/\mu_{pw}$", r"$l_s^0$"),
    "slip_roughness": (r"$R_a$", r"$l_s$"),
    "beta": (r"$e_n$", r"$h_b/d$"),
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("tables", nargs="+")
    a = ap.parse_args()
    for path in a.tables:
        law = os.path.splitext(os.path.basename(path))[0]
        data, fit = ([], [], []), ([], [])
        with open(path) as f:
            for row in csv.DictReader(l for l in f if not l.startswith("#")):
                x, y = float(row["x"]), float(row["y"])
                if row["kind"] == "data":
                    e = row.get("y_err", "")
                    data[0].append(x), data[1].append(y)
                    data[2].append(float(e) if e not in ("", "nan") else 0.0)
                else:
                    fit[0].append(x), fit[1].append(y)
        if not data[0]:
            continue
        fig, ax = plt.subplots(figsize=(4.5, 3.6))
        ax.errorbar(data[0], data[1], yerr=data[2], fmt="o", ms=3, capsize=2, label="data")
        if fit[0]:
            ax.plot(fit[0], fit[1], "-", label="fit")
        xl, yl = LABELS.get(law, ("x", "y"))
        ax.set_xlabel(xl), ax.set_ylabel(yl), ax.set_title(law), ax.legend(fontsize=8)
        fig.tight_layout()
        fd, tmp = tempfile.mkstemp(suffix=".png", dir=a.out)
        os.close(fd)
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, os.path.join(a.out, law + ".png"))
        plt.close(fig)


if __name__ == "__main__":
    main()
