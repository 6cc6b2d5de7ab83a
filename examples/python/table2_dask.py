"""A Table II subset of the paper's Sec. IV campaign on a local Dask cluster, the success rates as a pandas
table beside the paper's published NTP.

    python examples/python/table2_dask.py [--limit-lines 20] [--workers 2] [--scheduler ADDRESS]

With --scheduler tcp://HOST:8786 it runs on an existing Dask cluster instead (its workers need the wristpass
wheel installed). pandas is optional: without it the rates are printed as a plain dict.
"""

import argparse

from distributed import Client, LocalCluster

import wristpass as wp



def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--limit-lines", type=int, default=20, help="lines per offset (subsample)")
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    args = parser.parse_args()

    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)

    with client:
        result = wp.campaign(
            offsets_mm=[0, 1, 2, 5, 10],
            speeds=[0.1, 0.4],
            methods=["paper", "predictive"],
            limit_lines=args.limit_lines,
            executor=client,
            chunk_size=16,
        )

    print(f"{len(result.records['id'])} records ({args.limit_lines}-line subsample per offset)")
    try:
        import pandas as pd
    except ImportError:
        print("pandas is not installed: rates as a dict")
        print(result.rates())
    else:
        print(pd.DataFrame(result.rates()).round(1).to_string(index=False))


# Dask starts its worker processes by re-importing this file: the guard keeps them from running it.
if __name__ == "__main__":
    main()
