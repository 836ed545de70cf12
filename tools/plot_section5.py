#!/usr/bin/python3
"""Figures 1-3 of the paper from the CSVs that `teleop sim figures` writes. Usage: plot_section5.py DIR"""
import sys

from plotting import plt, read_columns, save


def main(out):
    polar = read_columns(f"{out}/passive_attenuation.csv")
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="polar")
    ax.plot(polar["angle"], polar["speed_per_force"], lw=2)
    ax.set_title("Fig. 1: passive fixture, proxy speed per unit force\n"
                 "by direction of the force (delta_d at 0 deg)", fontsize=9)
    save(fig, f"{out}/fig1_passive_attenuation.png", dpi=120)

    analytic = read_columns(f"{out}/active_analytic.csv")
    for number, fixture in ((2, "active"), (3, "passive")):
        fig, ax = plt.subplots(figsize=(7, 4))
        for guidance, style in (("off", "-"), ("on", "--")):
            trace = read_columns(f"{out}/step_{fixture}_sg_{guidance}.csv")
            ax.plot(trace["t"], trace["v_m"], style, label=f"master velocity, speed guidance {guidance}")
        released = max(t for t, f in zip(trace["t"], trace["f_h"]) if f != 0.0)
        if fixture == "active":
            shown = [(t, v) for t, v in zip(analytic["t"], analytic["v_m"]) if t <= released]
            ax.plot([t for t, _ in shown], [v for _, v in shown], ":", color="k",
                    label="closed form of G(s) (step, until release)")
        ax.axvline(x=released, color="0.7", lw=0.8, label="hand released")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("master velocity")
        ax.set_title(f"Fig. {number}: {fixture} fixture, master response to a step of 0.4 (table I)")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        save(fig, f"{out}/fig{number}_{fixture}_step.png", dpi=120)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: plot_section5.py DIR")
    main(sys.argv[1])
