"""Run directories written as the run happens, so a crash loses at most the iteration in flight.

Layout of ``RUN_DIR``::

    run.json            what was run (drawing, seed, policy, env config), written first
    target.png          the target drawing
    iter_01/ …          per execution: plan.json, captured.png, rectified.png, overlap.png,
                        assessment.json, state.json (env state to resume from), nodes.json
                        (action slots → node ids, and each node's status; runs before it lack it)
    log.jsonl           one line per finished execution (flushed and fsynced)
    montage.png, progress.png, summary.json   at the end (like thesis Fig 5.7–5.13)
    report.html         written by ``robodraw run`` / ``demo`` at the end, or ``robodraw report``

Each ``iter_NN`` is written to a temporary folder and renamed when complete; ``resume``
continues from the last complete one without re-executing it.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from robodraw_core.errors import InputError


def _write_png(path: Path, img: np.ndarray) -> None:
    arr = np.asarray(img)
    if arr.dtype == bool:
        arr = np.where(arr, 0, 255).astype(np.uint8)  # ink black on white
    if arr.ndim == 3:
        arr = cv2.cvtColor(arr, cv2.COLOR_RGB2BGR)
    if not cv2.imwrite(str(path), arr):
        raise OSError(f"{path}: could not write image")


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


class RunLog:
    def __init__(self, run_dir: str | Path) -> None:
        self.dir = Path(run_dir)

    # --- writing ---------------------------------------------------------------------
    def start(self, meta: dict[str, Any], target: np.ndarray) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        (self.dir / "run.json").write_text(json.dumps(meta, indent=1, default=_json_default))
        _write_png(self.dir / "target.png", target)

    def record(self, index: int, env: Any, info: dict[str, Any], action: np.ndarray | None,
               policy_state: dict[str, Any] | None = None) -> Path:
        """Write execution ``index`` (1-based) of ``env``'s episode, atomically.

        ``policy_state``: what a memoryful policy (proportional, ILC) will read besides the
        next observation, saved beside the env's state so a resumed run acts as the
        uninterrupted one would."""
        u = env.unwrapped
        final = self.dir / f"iter_{index:02d}"
        tmp = self.dir / f".iter_{index:02d}.tmp"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir(parents=True)
        u.plan.save(tmp / "plan.json")
        ex = u.last_execution
        if ex is not None and ex.captured is not None:
            _write_png(tmp / "captured.png", ex.captured)
        _write_png(tmp / "rectified.png", u.episode.rectified)
        _write_png(tmp / "overlap.png", u.overlap_picture())
        (tmp / "assessment.json").write_text(json.dumps(info, default=_json_default))
        state = u.get_state()
        if policy_state is not None:
            state["policy"] = policy_state
        (tmp / "state.json").write_text(json.dumps(state, default=_json_default))
        if hasattr(u, "node_status"):  # what the report's node table shows, as the env saw it
            nodes = {"slots": u.slots, "status": {str(k): [bool(ok), float(gap)]
                                                  for k, (ok, gap) in u.node_status().items()}}
            (tmp / "nodes.json").write_text(json.dumps(nodes, default=_json_default))
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
        line = {k: v for k, v in info.items() if k not in ("assessment", "rectification")}
        line["index"] = index
        line["log_offset"] = index - int(info.get("executions", index))
        if action is not None:
            line["action"] = np.asarray(action).round(4).tolist()
        with open(self.dir / "log.jsonl", "a", encoding="utf-8") as fh:
            fh.write(json.dumps(line, default=_json_default) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        return final

    # --- reading ---------------------------------------------------------------------
    def meta(self) -> dict[str, Any]:
        p = self.dir / "run.json"
        if not p.is_file():
            raise InputError(f"{self.dir}: not a run directory (no run.json)")
        try:
            return json.loads(p.read_text())
        except json.JSONDecodeError as exc:
            raise InputError(f"{p}: malformed JSON: {exc}") from None

    def entries(self) -> list[dict[str, Any]]:
        """Logged executions whose folder is complete, in order (a torn last line is ignored)."""
        p = self.dir / "log.jsonl"
        out: list[dict[str, Any]] = []
        if not p.is_file():
            return out
        for line in p.read_text(encoding="utf-8").splitlines():
            try:
                e = json.loads(line)
            except json.JSONDecodeError:
                break  # the line in flight when the run died
            if (self.dir / f"iter_{int(e['index']):02d}" / "state.json").is_file():
                out.append(e)
        return out

    def _last_assessed(self, entries: list[dict[str, Any]]) -> int | None:
        """Position in ``entries`` of the last execution that ran to its end (an aborted one
        has no assessment a policy may act on)."""
        for k in range(len(entries) - 1, -1, -1):
            if not entries[k].get("aborted"):
                return k
        return None

    def index_offset(self) -> int:
        """How far the run's execution index is ahead of the env's own count on resume: every
        aborted execution keeps its own index (and files), but the env resumes from the last
        one that was assessed, so the executions after it are numbered past the aborted ones."""
        entries = self.entries()
        k = self._last_assessed(entries)
        base = int(entries[k].get("log_offset", 0)) if k is not None else 0
        return base + len(entries) - (k + 1 if k is not None else 0)

    def resume_state(self) -> dict[str, Any] | None:
        """The env state after the last complete execution that was assessed, with its
        rectified ink (None: there is none — the run starts again from the preliminary scheme)."""
        entries = self.entries()
        k = self._last_assessed(entries)
        if k is None:
            return None
        d = self.dir / f"iter_{int(entries[k]['index']):02d}"
        state = json.loads((d / "state.json").read_text())
        rect = cv2.imread(str(d / "rectified.png"), cv2.IMREAD_GRAYSCALE)
        if rect is None:
            raise InputError(f"{d / 'rectified.png'}: unreadable; cannot resume")
        state["rectified"] = rect < 128
        return state

    # --- the end ----------------------------------------------------------------------
    def finish(self, summary: dict[str, Any]) -> dict[str, Path]:
        entries = self.entries()
        (self.dir / "summary.json").write_text(json.dumps(summary, indent=1, default=_json_default))
        out = {"summary": self.dir / "summary.json"}
        if entries:
            out["montage"] = self.write_montage(entries)
            out["progress"] = self.write_progress(entries)
        return out

    def write_montage(self, entries: list[dict[str, Any]], tile: int = 290) -> Path:
        tiles = []
        for e in entries:
            img = cv2.imread(str(self.dir / f"iter_{int(e['index']):02d}" / "overlap.png"))
            img = cv2.resize(img, (tile, tile), interpolation=cv2.INTER_AREA)
            label = f"#{e['index']} z={e['z_mm']:.1f}mm IoU={e['iou']:.2f} J={e['junctions_connected']}/{e['junctions_total']}"
            cv2.rectangle(img, (0, 0), (tile, 18), (255, 255, 255), -1)
            cv2.putText(img, label, (3, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1, cv2.LINE_AA)
            tiles.append(img)
        cols = min(4, len(tiles))
        rows = -(-len(tiles) // cols)
        canvas = np.full((rows * tile, cols * tile, 3), 255, np.uint8)
        for i, t in enumerate(tiles):
            r, c = divmod(i, cols)
            canvas[r * tile:(r + 1) * tile, c * tile:(c + 1) * tile] = t
        path = self.dir / "montage.png"
        cv2.imwrite(str(path), canvas)
        return path

    def write_progress(self, entries: list[dict[str, Any]]) -> Path:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        x = [e["index"] for e in entries]
        fig, ax = plt.subplots(1, 3, figsize=(11, 3.2))
        ax[0].plot(x, [e["iou"] for e in entries], "o-", label="IoU")
        ax[0].plot(x, [e["f1"] for e in entries], "s--", label="F1")
        ax[0].set_ylim(0, 1)
        ax[0].legend()
        ax[1].plot(x, [e["thickness_ratio"] for e in entries], "o-")
        ax[1].set_title("thickness ratio O_r / R_o")
        ax[2].plot(x, [e["junctions_connected"] for e in entries], "o-", label="connected")
        ax[2].plot(x, [e["junctions_total"] for e in entries], ":", label="junctions")
        ax[2].legend()
        for a in ax:
            a.set_xlabel("execution")
        fig.tight_layout()
        path = self.dir / "progress.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        return path
