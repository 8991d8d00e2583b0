"""`stewart-opt compare`: the distinct optima of every cost and which costs share them."""

from __future__ import annotations

from .common import EXIT_INTERRUPTED, EXIT_OK, add_multistart_parser, run_config


def cmd_compare(args) -> int:
    from ..report.plot import top_views
    from ..study.compare import compare, format_comparison
    from ..study.records import write_json_atomic

    config, out_dir, outcome = run_config(args)
    comparison = compare(outcome.records, list(config.costs))
    write_json_atomic(out_dir / "comparison.json", comparison)
    print(format_comparison(comparison))
    designs, titles = [], []
    for cost, groups in comparison["groups"].items():
        for index, group in enumerate(groups, 1):
            for member, design in enumerate(group["designs"][: args.family_members], 1):
                designs.append(design)
                family = f", member {member}/{group['distinct_designs']}" if group["distinct_designs"] > 1 else ""
                titles.append(f"{cost} optimum {index}{family}")
    if designs:
        print(f"top views: {top_views(designs, titles, out_dir / 'comparison.png')}")
    print(f"comparison: {out_dir / 'comparison.json'}")
    return EXIT_INTERRUPTED if outcome.interrupted else EXIT_OK


def add_parser(commands) -> None:
    compare_cmd = add_multistart_parser(commands, "compare", "distinct optima of every cost and which costs share them")
    compare_cmd.add_argument("--family-members", type=int, default=3, help="top views per family of optima [3]")
    compare_cmd.set_defaults(handler=cmd_compare)
