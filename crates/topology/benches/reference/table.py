"""Medians of the output of back_to_back.sh: ours (median over runs of the per-run median
CPU ms), giotto-ph and GUDHI (median CPU ms over runs), and the ratios.

usage: python table.py OUTPUT
"""
import json
import statistics as st
import sys


def main():
    ours, ref = {}, {}
    for line in open(sys.argv[1]):
        if line.startswith("ours"):
            for rec in line.split()[2:]:
                f = rec.split(",")
                ours.setdefault((int(f[0]), f[1]), []).append(float(f[5]))
        elif line.startswith("ref"):
            p = line.split(None, 4)
            d = json.loads(p[4])
            r = ref.setdefault((int(p[1]), p[2]), {"gph": [], "gudhi": [], "same": []})
            r["gph"].append(d["giotto_ph_seconds"] * 1e3)
            r["gudhi"].append(d["gudhi_seconds"] * 1e3)
            r["same"].append(all(x[0] for x in d["giotto_ph_same"] + d["gudhi_same"]))
    for key in sorted(ours):
        o = st.median(ours[key])
        g = st.median(ref[key]["gph"])
        u = st.median(ref[key]["gudhi"])
        print(
            f"N={key[0]} {key[1]}: ours {o:.3f} ms, giotto-ph {g:.2f} ({g / o:.2f}x), "
            f"GUDHI {u:.2f} ({u / o:.2f}x), fastest {min(g, u) / o:.2f}x, "
            f"diagrams same: {all(ref[key]['same'])}"
        )


if __name__ == "__main__":
    main()
