"""A design study on a local Dask cluster: the optimal passive suspension of the paper's full
car (Table 2) across body masses (+-20 %), wheelbases, speeds (10-40 m/s) and suspension-travel
weights, then the optimal parameters plotted across the study. (The road class is not an axis:
it scales the cost by a constant and leaves the optimal parameters unchanged.)

    python examples/python/design_study.py                 # 280 variants, 2 worker processes
    python examples/python/design_study.py --small         # 4 variants (what the tests run)
    python examples/python/design_study.py --scheduler tcp://host:8786   # an existing cluster

Needs: structured_h2, dask[distributed], matplotlib (pandas for the CSV). The same code runs
on a laptop's processes and on a cluster: only the Client changes.
"""

from __future__ import annotations

import argparse
import copy
import logging
import time

import numpy as np

from structured_h2 import study, vehicles

BASE = vehicles.preset("full-car-8dof")
BASE_WHEELBASE = max(c["x"] for c in BASE["corners"]) - min(c["x"] for c in BASE["corners"])


def variant_config(cfg: dict, params: dict) -> dict:
    """The config dict of one variant: the Table 2 car with the body mass and inertias scaled
    by ``mass_scale``, the axles moved to ``wheelbase`` (same front/rear split), at ``speed``
    on a class B road, with the weight ``deflection_weight`` on each suspension travel (the
    paper's is 120)."""
    car = copy.deepcopy(BASE)
    s = params["mass_scale"]
    car["body"]["mass"] *= s
    for k in ("roll_inertia", "pitch_inertia"):
        if car["body"].get(k) is not None:
            car["body"][k] *= s
    stretch = params["wheelbase"] / BASE_WHEELBASE
    for c in car["corners"]:
        c["x"] *= stretch
    car["name"] = f"full car, mass x{s:.2f}, wheelbase {params['wheelbase']:.2f} m"
    cfg = dict(cfg)
    cfg["vehicle"] = car
    cfg["road"] = {"speed": params["speed"], "class": "B"}
    cfg["cost"] = {"weights": {"deflection": params["deflection_weight"]}}
    return cfg


def axes(small: bool) -> dict:
    if small:
        return {
            "mass_scale": [0.8, 1.2],
            "wheelbase": [BASE_WHEELBASE],
            "speed": [10.0, 40.0],
            "deflection_weight": [120.0],
        }
    return {
        "mass_scale": list(np.linspace(0.8, 1.2, 5)),
        "wheelbase": [round(f * BASE_WHEELBASE, 3) for f in (0.9, 1.0, 1.1, 1.2)],
        "speed": [10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0],
        "deflection_weight": [120.0, 240.0],
    }


def plot(records: list, out: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    wb = sorted({r["wheelbase"] for r in records}, key=lambda w: abs(w - BASE_WHEELBASE))[0]
    dw = 120.0
    for ax, (name, unit) in zip(
        axs.flat, [("kf", "N/m"), ("cf", "N s/m"), ("kr", "N/m"), ("cr", "N s/m")]
    ):
        for s in sorted({r["mass_scale"] for r in records}):
            rs = sorted(
                (r for r in records if r["mass_scale"] == s and r["wheelbase"] == wb and r["deflection_weight"] == dw),
                key=lambda r: r["speed"],
            )
            ax.plot([r["speed"] for r in rs], [r[name] for r in rs], marker="o", label=f"mass x{s:.2f}")
        ax.set_title(f"optimal {name}")
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
    for ax in axs[1]:
        ax.set_xlabel("speed [m/s]")
    axs[0, 0].legend(fontsize=8)
    fig.suptitle(
        f"Optimal passive parameters (per wheel), wheelbase {wb:.2f} m, travel weight {dw:g}, class B road"
    )
    fig.tight_layout()
    fig.savefig(out, dpi=120)


def main(argv=None) -> list:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--small", action="store_true", help="4 variants (a smoke test)")
    ap.add_argument("--workers", type=int, default=2, help="local worker processes")
    ap.add_argument("--scheduler", help="address of an existing Dask scheduler")
    ap.add_argument("--out", default="design_study.png", help="the figure (PNG)")
    ap.add_argument("--csv", help="also write the records as CSV (needs pandas)")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    variants = study.grid({}, axes(args.small), transform=variant_config)
    t0 = time.perf_counter()
    if args.scheduler:
        with Client(args.scheduler) as client:
            records = study.map(study.optimize_variant, variants, executor=client)
    else:
        with LocalCluster(
            n_workers=args.workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster, Client(cluster) as client:
            records = study.map(study.optimize_variant, variants, executor=client)
    dt = time.perf_counter() - t0
    print(f"{len(records)} variants optimized in {dt:.1f} s")
    print(f"{'mass':>6} {'wb [m]':>7} {'v [m/s]':>8} {'w_d':>5} {'kf':>9} {'cf':>8} {'kr':>9} {'cr':>8} {'H2':>7}")
    for r in records[: 10 if not args.small else None]:
        print(
            f"{r['mass_scale']:6.2f} {r['wheelbase']:7.3f} {r['speed']:8.1f} {r['deflection_weight']:5g} "
            f"{r['kf']:9.1f} {r['cf']:8.1f} {r['kr']:9.1f} {r['cr']:8.1f} {r['h2_norm']:7.4f}"
        )
    if args.csv:
        study.to_dataframe(records).to_csv(args.csv, index=False)
    plot(records, args.out)
    print(f"figure: {args.out}")
    return records


if __name__ == "__main__":
    main()
