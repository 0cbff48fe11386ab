"""Medians of the output of back_to_back.sh: ours (median over runs of the per-run median
CPU ms), giotto-ph, ripser.py and GUDHI (median over runs of each run's median CPU ms per
call), and the ratios.

usage: python table.py OUTPUT
"""
import json
import statistics as st
import sys

TOOLS = [("giotto-ph", "giotto_ph"), ("ripser.py", "ripser"), ("GUDHI", "gudhi")]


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
            r = ref.setdefault((int(p[1]), p[2]), {"same": []})
            for _, k in TOOLS:
                if f"{k}_seconds" in d:
                    r.setdefault(k, []).append(d[f"{k}_seconds"] * 1e3)
                    r["same"].append(all(x[0] for x in d[f"{k}_same"]))
    for key in sorted(ours):
        o = st.median(ours[key])
        r = ref[key]
        times = {name: st.median(r[k]) for name, k in TOOLS if k in r}
        parts = ", ".join(f"{name} {t:.2f} ({t / o:.2f}x)" for name, t in times.items())
        fastest = min(times, key=times.get)
        print(
            f"N={key[0]} {key[1]}: ours {o:.3f} ms, {parts}, fastest {fastest} "
            f"{times[fastest] / o:.2f}x, diagrams same: {all(r['same'])}"
        )


if __name__ == "__main__":
    main()
