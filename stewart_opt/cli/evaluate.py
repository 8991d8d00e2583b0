"""`stewart-opt evaluate`: the indices of one design."""

from __future__ import annotations

import json

from ..model.design import DESIGN_NAMES, parse_design
from ..model.indices import evaluate_design
from ..study.errors import ConfigError
from .common import EXIT_OK


def _format_indices(design: dict, indices) -> str:
    lines = ["design: " + ", ".join(f"{n}={design[n]:g}" for n in DESIGN_NAMES)]
    if indices.reason:
        lines.append(f"singular: {indices.reason}")

    def number(value):
        return "inf (singular)" if value == float("inf") else ("n/a" if value is None else f"{value:.10g}")

    lines += [
        f"cond(M)        {number(indices.cond_M)}",
        f"cond(J)        {number(indices.cond_J)}   (L = platform circumradius)",
        f"|det M|        {number(indices.det_M)}",
        f"mean sigma(M)  {number(indices.mean_sigma_M)}",
        f"min sigma(M)   {number(indices.min_sigma_M)}",
    ]
    if indices.sigma_M is not None:
        lines.append("sigma(M)       " + " ".join(f"{s:.6g}" for s in indices.sigma_M))
    return "\n".join(lines)


def cmd_evaluate(args) -> int:
    try:
        design = parse_design(args.design)
        indices = evaluate_design(design)
    except ValueError as error:
        raise ConfigError("--design", "", str(error)) from None
    if args.json:
        print(json.dumps({"design": design} | indices.to_json(), indent=1))
    else:
        print(_format_indices(design, indices))
    return EXIT_OK


def add_parser(commands) -> None:
    evaluate = commands.add_parser("evaluate", help="indices of one design at its neutral pose")
    evaluate.add_argument("--design", required=True, help="e.g. a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732")
    evaluate.add_argument("--json", action="store_true", help="print a JSON object")
    evaluate.set_defaults(handler=cmd_evaluate)
