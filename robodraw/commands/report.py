"""``robodraw report``: an HTML page for a run directory, or for a comparison of policies."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="write an HTML report of a run directory or a compare/evaluate JSON")
    p.add_argument("path", help="a run directory (robodraw run / demo --out) or a JSON from "
                   "robodraw compare / evaluate --json")
    p.add_argument("--out", default=None,
                   help="HTML file (default: RUN_DIR/report.html, or the JSON's name with .html)")
    p.add_argument("--link-images", action="store_true",
                   help="refer to the images beside the page instead of embedding them (a smaller "
                        "file that must stay where it can reach them)")
    p.add_argument("--screenshot", default=None, metavar="PNG",
                   help="also render the page with headless Chromium into this PNG")
    p.add_argument("--execution", type=int, default=None,
                   help="with --screenshot: the execution the page shows (default: the last)")
    p.add_argument("--window", default="1280x1400", help="with --screenshot: the viewport, WIDTHxHEIGHT "
                   "(the PNG is re-encoded with fewer colours to stay under 200 kB)")
    p.add_argument("--watch", type=float, default=None, metavar="SECONDS",
                   help="for a run in progress: rewrite the page every SECONDS until the run ends "
                        "(the open page reloads itself meanwhile)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from robodraw_core.errors import ConfigError, InputError

    src = Path(args.path)
    if args.watch is not None and not (args.watch > 0):
        raise ConfigError(f"--watch: expected seconds > 0, got {args.watch}")
    if src.is_dir() and args.watch:
        import sys

        from agents.reports.run_page import load_run, watch_run_report

        def said(path: Path, r: object) -> None:
            if not args.json:
                print(f"report: {path} ({len(r.executions)} executions"  # type: ignore[attr-defined]
                      f"{'' if r.summary is not None else ', run in progress'})", file=sys.stderr)  # type: ignore[attr-defined]

        path = watch_run_report(src, args.out, embed=not args.link_images, every_s=args.watch, on_write=said)
        kind, n = "run", len(load_run(src).executions)
    elif src.is_dir():
        from agents.reports.run_page import load_run, write_run_report

        path = write_run_report(src, args.out, embed=not args.link_images)
        kind, n = "run", len(load_run(src).executions)
    elif src.is_file():
        from agents.reports.compare_page import load_compare, write_compare_report

        path = write_compare_report(src, args.out, embed=not args.link_images)
        kind, n = "compare", len(load_compare(src))
    else:
        raise InputError(f"{src}: no such run directory or JSON file")
    result: dict[str, object] = {"report": str(path), "kind": kind,
                                 ("executions" if kind == "run" else "policies"): n}
    if args.screenshot:
        from agents.reports.browser import screenshot

        frag = f"exec={args.execution}" if args.execution is not None else ""
        w, _, h = args.window.partition("x")
        if not (w.isdigit() and h.isdigit() and int(w) >= 200 and int(h) >= 200):
            raise ConfigError(f"--window: expected WIDTHxHEIGHT in px (each >= 200), got {args.window!r}")
        result["screenshot"] = str(screenshot(path, args.screenshot, fragment=frag, width=int(w),
                                              height=int(h), max_bytes=200_000))
    if args.json:
        print(json.dumps(result))
    else:
        print(f"report: {path}")
        if "screenshot" in result:
            print(f"screenshot: {result['screenshot']}")
    return 0
