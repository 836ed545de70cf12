#!/usr/bin/python3
"""Figures of `teleop sim delay-sweep`. Usage: plot_delay_sweep.py DIR

DIR/delay_sweep.png: max force, energy pumped into the hand and settling time against the one-way
delay, TDPA on and off. DIR/delay_run.png: one run (force, velocity, observed energy, controller
damping over time), TDPA on and off."""
import sys

from plotting import plt, read_columns, save


def main(out):
    rows = read_columns(f"{out}/delay_sweep.csv")
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for tdpa, style, label in ((0.0, "o--", "TDPA off"), (1.0, "s-", "TDPA on")):
        idx = [i for i, t in enumerate(rows["tdpa"]) if t == tdpa]
        d = [rows["delay_ms"][i] for i in idx]
        axes[0].plot(d, [rows["max_force"][i] for i in idx], style, label=label)
        axes[1].plot(d, [max(rows["energy_pumped"][i], 1e-6) for i in idx], style, label=label)
        settle = [rows["settling"][i] if rows["settling"][i] >= 0 else float("nan") for i in idx]
        axes[2].plot(d, settle, style, label=label)
        never = [x for x, i in zip(d, idx) if rows["settling"][i] < 0]
        if never:
            axes[2].plot(never, [3.0] * len(never), "x", color="r", ms=9,
                         label=f"{label}: never settles")
    axes[0].set_ylabel("max force on the master (N)")
    axes[1].set_ylabel("energy pumped into the hand (J)")
    axes[1].set_yscale("log")
    axes[2].set_ylabel("settling after release (s)")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("one-way delay (ms)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Stiff wall through a delayed channel (teleop sim delay-sweep)", fontsize=10)
    save(fig, f"{out}/delay_sweep.png", dpi=110)

    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for name, style in (("off", "-"), ("on", "-")):
        run = read_columns(f"{out}/run_{name}.csv")
        label = f"TDPA {name}"
        axes[0].plot(run["t"], run["f"], style, lw=0.8, label=label)
        axes[1].plot(run["t"], run["v"], style, lw=0.8, label=label)
        axes[2].plot(run["t"], run["E_channel"], style, lw=0.8, label=f"{label}: channel energy")
        if name == "on":
            axes[2].plot(run["t"], run["W_M"], ":", lw=0.8, label="TDPA on: master budget W_M")
            axes[3].plot(run["t"], run["alpha"], lw=0.8, color="C1", label="master damping alpha")
    axes[0].set_ylabel("force on master (N)")
    axes[1].set_ylabel("master velocity (m/s)")
    axes[2].set_ylabel("observed energy (J)")
    axes[2].set_yscale("symlog", linthresh=1e-4)
    axes[3].set_ylabel("alpha (N s/m)")
    axes[3].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("One run of the sweep: 100 ms one-way, wall pushed then released", fontsize=10)
    save(fig, f"{out}/delay_run.png", dpi=110)


if __name__ == "__main__":
    main(sys.argv[1])
