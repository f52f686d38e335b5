#!/usr/bin/python3
"""contacts_to_basalt.py IN OUT: LAMMPS contacts.dump of this deck -> `basalt import --contacts`.

In: ENTRIES index c_pid[1] c_pid[2] c_pf[1..8] = index, id1, id2, |x1-x2|, Fn (normal force
magnitude, > 0 repulsive), Ft on id1 (3), x1 - x2 (3). Out: ENTRIES id1 id2 fx fy fz with the
force on id1 from id2, F = Fn (x1-x2)/|x1-x2| + Ft; neighbour pairs without contact (F = 0)
are dropped.
"""
import math
import sys


def main(src, dst):
    with open(src) as f, open(dst, "w") as out:
        lines = f.read().splitlines()
        i = 0
        while i < len(lines):
            if lines[i].startswith("ITEM: TIMESTEP"):
                step = lines[i + 1]
                n = int(lines[i + 3])
                box = lines[i + 4:i + 8]
                rows = []
                for line in lines[i + 9:i + 9 + n]:
                    v = line.split()
                    fn, ft = float(v[4]), [float(x) for x in v[5:8]]
                    d = [float(x) for x in v[8:11]]
                    r = math.sqrt(sum(x * x for x in d))
                    if r == 0 or (fn == 0 and not any(ft)):
                        continue
                    f_ = [fn * d[k] / r + ft[k] for k in range(3)]
                    rows.append(f"{v[1]} {v[2]} {f_[0]:.9g} {f_[1]:.9g} {f_[2]:.9g}")
                out.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\n")
                out.write("\n".join(box) + "\nITEM: ENTRIES id1 id2 fx fy fz\n")
                if rows:
                    out.write("\n".join(rows) + "\n")
                i += 9 + n
            else:
                i += 1


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
