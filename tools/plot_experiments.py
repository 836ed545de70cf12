#!/usr/bin/python3
"""Figures of the section VI experiments from the CSVs `teleop sim experiment` writes.

Usage: plot_experiments.py speed-matching|speed-discovery|trajectory-matching|pause DIR
"""
import glob
import os
import sys

from plotting import plt, read_columns, save

CONDITIONS = [("freehand", "Freehand"), ("passive_sg", "Passive, speed guidance"),
              ("passive", "Passive, no speed guidance"), ("active_sg", "Active, speed guidance"),
              ("active", "Active, no speed guidance")]


def smooth(values, n):
    out, acc = [], 0.0
    for i, v in enumerate(values):
        acc += v
        if i >= n:
            acc -= values[i - n]
        out.append(acc / min(i + 1, n))
    return out


def trend(ax, errors, scale, ylabel):
    for name, label in CONDITIONS:
        trials = [int(t) for t, c in zip(errors["trial"], errors["condition"]) if c == name]
        values = [e * scale for e, c in zip(errors[ylabel], errors["condition"]) if c == name]
        if trials:
            ax.plot(trials, values, "o-", label=label, ms=3)
    ax.set_xlabel("trial")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def speed_matching(d):
    fig, axes = plt.subplots(1, len(CONDITIONS), figsize=(18, 3.6), sharey=True)
    for ax, (name, label) in zip(axes, CONDITIONS):
        files = sorted(glob.glob(f"{d}/{name}_trial*.csv"), key=lambda p: int(p.split("trial")[-1][:-4]))
        t = read_columns(files[-1])
        ax.plot(t["x"], t["v_d"], "-", color="goldenrod", lw=2, label="v_d(x)")
        ax.plot(t["x"], t["vx"], "--", color="purple", label="v_u(x)")
        ax.set_title(f"{label}\n(trial {len(files)})", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_xlim(0.0, 0.15)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("speed (m/s)")
    axes[0].legend(fontsize=8)
    fig.suptitle("Fig. 4 style: speed matching, desired v_d(x) and user v_u(x)", fontsize=10)
    save(fig, f"{d}/fig4_speed_matching.png", dpi=110)
    fig, ax = plt.subplots(figsize=(7, 4))
    trend(ax, read_columns(f"{d}/errors.csv"), 1e4, "error_m2_per_s")
    ax.set_ylabel("Err (eq. 23), cm^2/s")
    ax.set_title("Speed matching: error over consecutive trials", fontsize=10)
    save(fig, f"{d}/trend_speed_matching.png", dpi=110)


def speed_discovery(d):
    errors = read_columns(f"{d}/errors.csv")
    picks = []
    for sinusoidal in (1, 0):
        for k, s in enumerate(errors["sinusoidal"]):
            if int(s) == sinusoidal:
                picks.append((int(errors["trial"][k]), errors["profile"][k]))
                break
    fig, axes = plt.subplots(len(picks), 2, figsize=(11, 3.3 * len(picks)), squeeze=False)
    for row, (trial, profile) in enumerate(picks):
        t = read_columns(f"{d}/trial{trial}_{profile}.csv")
        axes[row][0].plot(t["t"], t["v_d"], color="goldenrod", lw=1.5, label="desired speed v_d")
        axes[row][0].plot(t["t"], t["speed"], color="purple", lw=0.8, label="user speed")
        axes[row][0].set_ylabel("m/s")
        axes[row][0].set_title(f"trial {trial}: {profile}", fontsize=9)
        err = [abs(a - b) for a, b in zip(t["v_d"], t["speed"])]
        axes[row][1].plot(t["t"], err, color="0.7", lw=0.6, label="|v_d - v|")
        axes[row][1].plot(t["t"], smooth(err, 100), color="k", lw=1.5, label="1 s mean")
        axes[row][1].set_ylabel("error (m/s)")
        for ax in axes[row]:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
            ax.set_xlabel("t (s)")
    fig.suptitle("Fig. 5 style: passive fixture, haptics only, unknown speed profile", fontsize=10)
    save(fig, f"{d}/fig5_speed_discovery.png", dpi=110)
    fig, ax = plt.subplots(figsize=(6, 4))
    for k in range(len(errors["trial"])):
        color = "tab:blue" if int(errors["sinusoidal"][k]) else "tab:orange"
        ax.plot([0, 1], [errors["early_error_m_per_s"][k] * 1e3, errors["late_error_m_per_s"][k] * 1e3],
                "o-", color=color, alpha=0.6)
    ax.set_xticks([0, 1], ["first quarter", "last quarter"])
    ax.set_ylabel("mean |v_d - v| (mm/s)")
    ax.set_title("Speed discovery: blue sinusoidal, orange constant", fontsize=10)
    ax.grid(alpha=0.3)
    save(fig, f"{d}/trend_speed_discovery.png", dpi=110)


def trajectory_matching(d):
    ref = read_columns(f"{d}/reference.csv")
    fig = plt.figure(figsize=(11, 3.2 * len(CONDITIONS)))
    for row, (name, label) in enumerate(CONDITIONS):
        t = read_columns(f"{d}/{name}_trial1.csv")
        ax = fig.add_subplot(len(CONDITIONS), 2, 2 * row + 1, projection="3d")
        ax.plot(ref["x"], ref["y"], ref["z"], color="goldenrod", lw=1.5, label="demonstration")
        ax.plot(t["x"], t["y"], t["z"], "--", color="purple", lw=0.8, label="user")
        ax.set_title(label, fontsize=9)
        ax.tick_params(labelsize=6)
        if row == 0:
            ax.legend(fontsize=7)
        ax2 = fig.add_subplot(len(CONDITIONS), 2, 2 * row + 2)
        ax2.plot(t["t"], t["v_d"], color="goldenrod", lw=1.5, label="guidance speed v(c(R, x))")
        ax2.plot(t["t"], t["speed"], color="purple", lw=0.8, label="user speed")
        ax2.set_xlabel("t (s)")
        ax2.set_ylabel("m/s")
        ax2.grid(alpha=0.3)
        if row == 0:
            ax2.legend(fontsize=7)
    fig.suptitle("Fig. 6 style: following a demonstrated spiral about x (trial 1)", fontsize=10)
    save(fig, f"{d}/fig6_trajectory_matching.png", dpi=100)
    errors = read_columns(f"{d}/errors.csv")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    trend(axes[0], errors, 1e3, "err_p_m")
    axes[0].set_ylabel("Err_p (mm)")
    trend(axes[1], errors, 1e3, "err_s_m")
    axes[1].set_ylabel("Err_s (mm)")
    fig.suptitle("Trajectory matching: errors per trial (independent students)", fontsize=10)
    save(fig, f"{d}/trend_trajectory_matching.png", dpi=110)


def pause(d):
    p = read_columns(f"{d}/profiles.csv")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    axes[0].plot(p["s"], p["v_paper"], color="tab:red", label="paper: demonstrated speed")
    axes[0].plot(p["s"], p["v_ours"], color="tab:green", label="ours: pause bridged, floor")
    axes[0].set_xlabel("s")
    axes[0].set_ylabel("v(s) (m/s)")
    axes[0].set_title("Guidance speed from a demonstration with a pause", fontsize=9)
    for name, color, style in (("paper_zero_input", "tab:red", "-"), ("ours_zero_input", "tab:green", "-"),
                               ("paper_student", "tab:red", "--"), ("ours_student", "tab:green", "--")):
        if os.path.exists(f"{d}/{name}.csv"):
            t = read_columns(f"{d}/{name}.csv")
            axes[1].plot(t["t"], t["s"], style, color=color, label=name.replace("_", " "))
    axes[1].set_xlabel("t (s)")
    axes[1].set_ylabel("matched s")
    axes[1].set_title("Active fixture with speed guidance replaying it", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save(fig, f"{d}/fig_pause.png", dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    {"speed-matching": speed_matching, "speed-discovery": speed_discovery,
     "trajectory-matching": trajectory_matching, "pause": pause}[sys.argv[1]](sys.argv[2])
