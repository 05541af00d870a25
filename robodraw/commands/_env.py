"""Shared wiring for the commands that build an env (run, evaluate, demo)."""

from __future__ import annotations

import argparse
from typing import Any


def add_env_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=("sim", "hardware"), default="sim")
    p.add_argument("--config", default=None, help="env YAML (default: configs/env.yaml)")
    p.add_argument("--env-id", default="robodraw/Draw-v0", help="registered env id (variant)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-iterations", type=int, default=None, help="executions per episode")
    p.add_argument("--hardware-profile", default=None, metavar="PATH",
                   help="robot profile YAML for --backend hardware (see configs/hardware/example.yaml)")
    p.add_argument("--precompensate", type=int, default=None, metavar="N",
                   help="rehearse up to N executions on the brush twin before each real one")
    p.add_argument("--twin", default=None, metavar="KIND",
                   help="the twin to rehearse on: auto (the profile's twin_brush, else fit) | fit "
                        "(draw and fit a calibration sheet) | mean | true (sim) | a brush YAML")


def make_env(args: argparse.Namespace, **overrides: Any) -> Any:
    import gymnasium as gym

    import robodraw_env
    from robodraw_core.errors import ConfigError

    if args.backend == "hardware":
        profile_path = getattr(args, "hardware_profile", None)
        if not profile_path:
            raise ConfigError("--backend hardware needs --hardware-profile PATH (the robot's profile "
                              "YAML; configs/hardware/example.yaml documents every key)")
        from hardware.hardware_executor import HardwareExecutor
        from hardware.profile import load_profile

        overrides.setdefault("executor", HardwareExecutor(load_profile(profile_path)))
        overrides.setdefault("rectification", "vision")  # no ground truth off the simulator
    if args.env_id not in robodraw_env.ENV_IDS:
        raise ConfigError(f"--env-id: expected one of {list(robodraw_env.ENV_IDS)}, got {args.env_id!r}")
    kwargs: dict[str, Any] = dict(overrides)
    if args.config:
        kwargs["config_path"] = args.config
    pre = getattr(args, "precompensate", None)
    if pre is not None:
        if pre < 0:
            raise ConfigError(f"--precompensate: expected >= 0, got {pre}")
        kwargs["precompensate"] = pre
    if getattr(args, "twin", None):
        kwargs["twin"] = args.twin
    if args.max_iterations is not None:
        if args.max_iterations < 1:
            raise ConfigError(f"--max-iterations: expected >= 1, got {args.max_iterations}")
        kwargs["max_iterations"] = args.max_iterations
    return gym.make(args.env_id, render_mode="rgb_array", **kwargs)


def print_progress(info: dict[str, Any]) -> None:
    import sys

    tol = f" ({info['f1_tolerant']:.3f} within 0.3 mm)" if info.get("f1_tolerant") is not None else ""
    print(f"  execution {info['executions']:2d}: z = {info['z_mm']:+.2f} mm  IoU {info['iou']:.3f}  "
          f"F1 {info['f1']:.3f}{tol}  O_r/R_o {info['thickness_ratio']:.2f}  junctions "
          f"{info['junctions_connected']}/{info['junctions_total']}  ends {info['ends_covered']}/"
          f"{info['ends_total']}" + ("  accepted" if info.get("accepted") else ""),
          file=sys.stderr, flush=True)
