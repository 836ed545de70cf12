#!/usr/bin/python3
"""Trajectories and forces of a `teleop launch --record-csv` run with slaves (docs/slave.md).

Usage: plot_slave.py RUN.csv OUT.png [--axis x|y|z] [--config CONFIG.yaml]

Top: the master, proxy and slave positions along the axis, and each slave's motion divided by
its motion scale about its start (dashed: on the proxy's curve while the slave follows).
Middle: the force on the master (rendered by the device), each slave's contact force and
force_scale x contact (dashed: on the master force in steady contact). Bottom: the slaves' force
on the proxy (sum) and each slave's status. The CSV has no scale column: the scales come from
the run's configuration (--config, needs python3-yaml); without it they are taken as 1 and the
scaled curves are left out.

CSV columns (tools/dds_commands.cpp, Monitor::WriteCsv): t_s,node,id, then three vectors:
master: position, applied force, velocity; proxy: x_p, f_cm, slaves' force on the proxy;
slave: position, contact force, target; then status, flags.
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    series = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            key = (r["node"], int(r["id"]))
            s = series.setdefault(key, {k: [] for k in ("t", "p", "f", "g", "status")})
            s["t"].append(float(r["t_s"]))
            s["p"].append([float(r["px"]), float(r["py"]), float(r["pz"])])
            s["f"].append([float(r["fx"]), float(r["fy"]), float(r["fz"])])
            s["g"].append([float(r["gx"]), float(r["gy"]), float(r["gz"])])
            s["status"].append(int(r["status"]))
    return series


def slave_scales(config_path):
    """{id: (motion scale per axis, force scale)} from the `slaves` list of a configuration."""
    if not config_path:
        return {}
    import yaml  # python3-yaml; only needed with --config.

    with open(config_path) as f:
        doc = yaml.safe_load(f) or {}
    out = {}
    for i, entry in enumerate(doc.get("slaves") or [{}]):
        sid = int(entry.get("id", i + 1))
        scale = (entry.get("scaling") or {}).get("scale", 1.0)
        if not isinstance(scale, list):
            scale = [scale] * 3
        force_scale = (entry.get("coupling") or {}).get("force_scale", 1.0)
        out[sid] = ([float(v) for v in scale], float(force_scale))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("csv")
    parser.add_argument("png")
    parser.add_argument("--axis", default="x", choices=["x", "y", "z"])
    parser.add_argument("--config", default="", help="configuration of the run (for the scales)")
    args = parser.parse_args()
    axis = "xyz".index(args.axis)
    series = read(args.csv)
    if ("master", 0) not in series:
        sys.exit(f"{args.csv}: no master samples")
    scales = slave_scales(args.config)
    slaves = sorted(k for k in series if k[0] == "slave")
    # t = 0: the proxy's first tracking sample (status 1), where it was reset on the master and
    # the operator's clock started. The recorder may miss the master's first ~0.1 s (discovery).
    proxy = series.get(("proxy", 0))
    tracking = [t for t, st in zip(proxy["t"], proxy["status"]) if st == 1] if proxy else []
    t0 = tracking[0] if tracking else series[("master", 0)]["t"][0]

    fig, (ax_x, ax_f, ax_p) = plt.subplots(3, 1, figsize=(9, 9), sharex=True,
                                          gridspec_kw={"height_ratios": [3, 3, 2]})
    for key, label, style in ((("master", 0), "master $x_m$", "k-"),
                              (("proxy", 0), "proxy $x_p$", "b-")):
        if key in series:
            s = series[key]
            ax_x.plot([t - t0 for t in s["t"]], [1e3 * p[axis] for p in s["p"]], style, lw=1,
                      label=label)
    for key in slaves:
        s = series[key]
        scale, force_scale = scales.get(key[1], ([1.0] * 3, 1.0))
        t = [v - t0 for v in s["t"]]
        x0 = s["p"][0][axis]
        ax_x.plot(t, [1e3 * p[axis] for p in s["p"]], lw=1.5, label=f"slave {key[1]} $x_s$")
        if scale[axis] != 1.0:
            ax_x.plot(t, [1e3 * (x0 + (p[axis] - x0) / scale[axis]) for p in s["p"]], "--", lw=1,
                      label=f"slave {key[1]} / {scale[axis]:g} (about its start)")
        ax_f.plot(t, [f[axis] for f in s["f"]], lw=1.2, label=f"slave {key[1]} contact force")
        if args.config:
            ax_f.plot(t, [force_scale * f[axis] for f in s["f"]], "--", lw=1.2,
                      label=f"{force_scale:g} x slave {key[1]} contact")
    m = series[("master", 0)]
    ax_f.plot([t - t0 for t in m["t"]], [f[axis] for f in m["f"]], "k-", lw=1,
              label="force on the master (device)")
    if ("proxy", 0) in series:
        p = series[("proxy", 0)]
        ax_p.plot([t - t0 for t in p["t"]], [g[axis] for g in p["g"]], "b-", lw=1,
                  label="slaves' force on the proxy (sum)")
    ax_s = ax_p.twinx()
    for key in slaves:
        s = series[key]
        ax_s.step([t - t0 for t in s["t"]], s["status"], where="post", lw=0.8, alpha=0.6,
                  label=f"slave {key[1]} status")
    ax_s.set_yticks([0, 1, 2, 3])
    ax_s.set_yticklabels(["waiting", "following", "proxy lost", "clutched"], fontsize=7)
    ax_x.set_ylabel(f"{args.axis} (mm)")
    ax_f.set_ylabel(f"force {args.axis} (N)")
    ax_p.set_ylabel("N")
    ax_p.set_xlabel("time since the proxy started tracking the master (s)")
    for ax in (ax_x, ax_f, ax_p):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    ax_x.set_title(f"Master, proxy and slave along {args.axis}; forces ({args.csv})", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.png, dpi=120)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
