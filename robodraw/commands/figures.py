"""``robodraw figures``: render the README's figure tables from the committed records, or
``--check`` that the README says what the records say."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("figures", help="render the README's figure tables from docs/figures records",
                       description="Render every table marked <!-- figures:NAME --> in the README "
                                   "from the records under docs/ (docs/figures, docs/fits).")
    p.add_argument("--check", action="store_true",
                   help="change nothing; exit 1 when a table differs from what its records render")
    p.add_argument("--readme", default=None, help="the README (default: the checkout's README.md)")
    p.add_argument("--records", default=None, help="the records' root (default: the checkout's docs/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from agents.reports.figures import Records, check, render
    from robodraw_core.errors import InputError

    root = Path(__file__).resolve().parents[2]
    readme = Path(args.readme) if args.readme else root / "README.md"
    records = Path(args.records) if args.records else root / "docs"
    if not readme.is_file():
        raise InputError(f"{readme}: no such README")
    if args.check:
        stale = check(readme, records)
        for name in stale:
            print(f"figures: table {name!r} in {readme} differs from what its records render "
                  f"(run `robodraw figures` to render it)", file=sys.stderr)
        if not stale:
            print(f"figures: every table in {readme} is what its records render")
        return 1 if stale else 0
    text = readme.read_text(encoding="utf-8")
    new, done = render(text, Records(records))
    if new != text:
        readme.write_text(new, encoding="utf-8")
    print(f"figures: rendered {', '.join(done) or 'no tables'} into {readme}"
          + ("" if new != text else " (unchanged)"))
    return 0
