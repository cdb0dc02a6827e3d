"""Maintainer tool for split runs of the Haslum 2019 ball-table suite (PPO, P × D grid).

The suite itself runs with the CLI: ``jaxrl-hrc run configs/hrc_suite.yaml --out DIR``. This
script adds the two stages a run split over several processes needs:

    PYTHONPATH=. python3 scripts/hrc_suite.py --config configs/hrc_suite.yaml --out DIR --pd-alone-only
    PYTHONPATH=. python3 scripts/hrc_suite.py --config configs/hrc_suite.yaml --out DIR --assemble-only

``--pd-alone-only`` computes the PD-alone baseline grid only; ``--groups-only`` trains and
evaluates the config's groups only (a process running some groups beside others, each in its
own DIR, merged afterwards); ``--assemble-only`` trains and evaluates nothing
and writes DIR/hrc.json and DIR/plots/*.png from the groups that finished (say, on another
machine). Without either flag it runs the whole suite, as the CLI does. Rerunning with the same
DIR resumes: finished stages are skipped. ``scripts/gpu/hrc_suite.sh`` uses all three.
``--merge DIR1 DIR2 ...`` merges suite folders that ran one config for consecutive seed ranges
(``seeds: 3``, then ``seeds: 2, seed_offset: 3``) into ``--out`` and assembles it
(``jaxrl_hrc.studies.hrc.merge``): how a suite too large for one call is continued.
"""

from __future__ import annotations

import argparse
import sys

from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.studies.hrc.suite import run_suite
from jaxrl_hrc.studies.hrc.suite_config import load_suite


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", help="suite YAML (configs/hrc_suite.yaml); required unless --merge")
    ap.add_argument("--out", required=True, help="output folder (reused to resume)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    ap.add_argument(
        "--assemble-only",
        action="store_true",
        help="train and evaluate nothing: summarise and plot the finished groups (say, after a GPU run)",
    )
    ap.add_argument(
        "--pd-alone-only",
        action="store_true",
        help="compute the PD-alone baseline grid only (shared by processes that split the groups)",
    )
    ap.add_argument(
        "--groups-only",
        action="store_true",
        help="train and evaluate the config's groups only: no PD-alone grid, no hrc.json (a process beside others)",
    )
    ap.add_argument(
        "--merge",
        nargs="+",
        metavar="DIR",
        help="suite folders of consecutive seed batches of one config: merge them into --out and assemble",
    )
    args = ap.parse_args(argv)
    if args.merge:
        from jaxrl_hrc.studies.hrc.merge import merge_seed_batches

        try:
            cfg = merge_seed_batches(args.merge, args.out)
        except (ValueError, FileNotFoundError) as err:
            print(f"hrc_suite: error: {err}", file=sys.stderr)
            return 2
        run_suite(cfg, args.out, show_progress=not args.quiet, assemble_only=True)
        return 0
    if not args.config:
        ap.error("--config is required (unless --merge)")
    if sum((args.assemble_only, args.pd_alone_only, args.groups_only)) > 1:
        print(
            "hrc_suite: error: --assemble-only, --pd-alone-only and --groups-only exclude each other", file=sys.stderr
        )
        return 2
    try:
        cfg = load_suite(args.config)
    except ConfigError as err:
        print(f"hrc_suite: error: {err}", file=sys.stderr)
        return 2
    run_suite(
        cfg,
        args.out,
        show_progress=not args.quiet,
        assemble_only=args.assemble_only,
        pd_alone_only=args.pd_alone_only,
        groups_only=args.groups_only,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
