"""One module per sub-command. Each defines ``register(subparsers)`` and ``run(args) -> int``.

Modules import only ``argparse`` at top level and their heavy dependencies inside ``run``,
so ``robodraw plan`` never pays for torch.
"""

COMMANDS: tuple[str, ...] = (
    "demo",
    "plan",
    "rectify",
    "camera",
    "run",
    "train",
    "evaluate",
    "calibrate",
    "stroke",
    "footprint",
    "bench",
    "replicate",
    "report",
    "hardware",
    "compare",
    "figures",
)
