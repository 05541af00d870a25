"""The extraction evaluation corpus, split into *tune* and *report* parts (see synthetic).

- ``tune``: the 70 characters of :data:`CORPUS` (KanjiVG) and 223 more
  (:data:`KANJIVG_TUNE_MORE`), each rendered with varied line width (3–12 px), ends that
  overshoot or stop short of the stroke they meet, wobble and blur
  (:func:`planners.ground_truth.varied_kanji_drawing`, seed 1); with hanzi-writer-data, 100
  Kai glyphs (:data:`KAI_TUNE_CHARS`) and 280 line drawings along the dataset's medians
  (:data:`LINE_TUNE_CHARS`, :func:`hanzi_line_drawing`), common characters in no report list.
  Settings are chosen here only.
- ``report``: 87 other KanjiVG characters (:data:`REPORT_CHARS`), rendered the same way with
  another seed, plus, when ``hanzi-writer-data`` is present, Kai glyphs of further characters
  (:data:`KAI_REPORT_CHARS`): filled brush outlines skeletonised by the extractor, with the
  dataset's stroke medians as ground truth, and line drawings of others
  (:data:`LINE_REPORT_CHARS`). The figures quoted are these.

:func:`evaluate` scores an extractor against the ground truth: the fraction of true strokes
recovered whole by one extracted stroke, junction recall/precision and the median time,
beside the naive skeleton-graph baseline (one stroke per edge between branch points).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from planners.extract import ExtractConfig, extract_plan, skeleton_strokes
from planners.ground_truth import (
    SyntheticDrawing,
    junction_recall,
    kanji_drawing,
    strokes_recovered,
    varied_kanji_drawing,
)
from planners.reserved import check_unreserved

# 70 characters (two listed twice): simple to dense, crosses, T/Y/L joints, boxes, hooks and dots
CORPUS = (
    "一二三十土王田口日目木本中大天火水手人入八力刀小山川工上下千万丸口石右左"
    "正生出本米来東車画書金長門雨花見言話語道森林様薬鳥馬魚電学校線飛風曜議織"
)
# More KanjiVG tune characters: the Kai and line tune characters (common ones, in order of use)
# that KanjiVG draws and no report list of any suite holds, so that the KanjiVG tune set is not
# smaller and easier than the report one (the old 70 lead, and render as they did)
KANJIVG_TUNE_MORE = (
    "永之也而不以其我他那有在是的和与及或又再但如果因所可能会把地得去家作看面民将法美声儿女机几最打"
    "位第相政教听气关加却五体笑立命活神件表路提更合做个着然起成当文行公老分此全部定等什便走次海使平"
    "世信并化代太眼比数安原死反放系利界制任清台共接特望毛算怎六指青跟院决保武候必父完深求甚技程江英"
    "派式息黄收倒持双越商片研找孩广委失网似若究造喜集宝拉随尽怕曾切克冷假病参楼答助送富雷胃苗猫肚朋"
    "背脚朝尾屏屈爬蚊蜜旦旬昆易映晨景暑晃省眠睛督盲湘味嘴吉含召叶吹咬嘛圈畏"
)
TUNE_CHARS = CORPUS + KANJIVG_TUNE_MORE
# characters in none of the tune set: hooks, boxes, dense T/L joints, crossings
REPORT_CHARS = (
    "丁了子字月用九方才寸冬夕外多名回図国園円内肉同向両西要買貝現理球玉主住注柱往性情事争急"
    "思意愛感想兄光元先洗選達通週遠近返追建延庭店席度広底座京都府県市町村区北南春夏秋弓引弱強"
)
SPLIT_SEEDS = {"tune": 1, "report": 2}
# Kai glyphs (hanzi-writer-data, from the Arphic PL KaitiM fonts), none in the sets above. The
# tune ones: the first 33 were the whole Kai tune set until the tune split was enlarged; the
# rest are common characters (taken in order of use) in no report list and not held out
KAI_TUNE_CHARS = (
    "永之也而不以其为我他你们这那有在是的和与及或又再但如果因所可能会把"
    "人大上地得生去家小天日发作看十本面三动民现将法实美声工儿正女机几最打位第相政口教听气关加却军入五"
    "万体处场书笑华立命活神件表车路提更合做"
)
KAI_REPORT_CHARS = "被让给从到对于自己很还就只常已经没无非每各些点头身心知说问题时间年星期今明昨早晚前后里东高低长短少好坏新旧快慢"
# Line drawings on the tune side: the first Kai tune characters (the old tune line set), then
# 247 common characters (every other one, in order of use, of those in no report list and not
# held out): boxes, hooks, L and T joints as often as writing has them
LINE_TUNE_CHARS = KAI_TUNE_CHARS[:33] + (
    "一中来个出下着过她么然起成当文行见公老两样分进此二种全话部定力等业什便走门次海使平世信并化代产山"
    "太眼别总师比目报马张难数安原应死金反放系利王界制任清台记共战接许特望毛请爱算义怎术六指青连资跟花"
    "院联权该红决保办武候必父完深求转甚技程江英派式息呢极黄收钱倒持设双越商片研找孩广议委际单导失网似"
    "专若读飞究造视喜虽集宝拉随尽讲杀怕调曾团终切克哪冷假胜举病参楼养答标助送跑画富雷课胃苗猫负贫贯贸"
    "赏赛顺颂颜肚肠朋背脚朝闯闷阔尾屏屈弹爬蚂蚊蜜旦旬昆易映晨景暑晃晕省盼眠睛督盲湘味嘴吉含召叶吹咖啊"
    "吵咬嘛喂嘻圈畏"
)
# Line drawings of hanzi-writer-data's stroke medians with each stroke's own brush width on the
# report side (a dataset, a rendering and widths unlike the KanjiVG tune drawings'): boxes,
# hooks, L and T joints
LINE_REPORT_CHARS = (
    "品器闻闭开固困圆围园四酉白百首直真具鼎曲典由甲申电黑量重童章竟音昌晶唱哥司句勺包河何叫"
    "吧吗吃喝员贵贝页顶项须预领君群郡局居届层尺尼巴色邑吕宫官管馆营串患忠虫蛇强弗沸费拂佛兑"
)


def _extend_to_outline(med: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Run a median's two ends straight on to the edge of its stroke's outline."""
    out = [med]
    h, w = mask.shape
    for which in (0, -1):
        p = med[which]
        q = med[min(len(med) - 1, 1)] if which == 0 else med[max(0, len(med) - 2)]
        t = p - q
        n = float(np.linalg.norm(t))
        if n < 1e-9:
            continue
        t /= n
        ext = []
        for k in range(1, 200):
            r = p + t * k
            x, y = int(round(r[0])), int(round(r[1]))
            if not (0 <= x < w and 0 <= y < h) or not mask[y, x]:
                break
            ext.append(r)
        if ext:
            e = np.array(ext)
            out = [e[::-1], *out] if which == 0 else [*out, e]
    return np.vstack(out)


def kai_drawing(char: str, size: int = 580) -> SyntheticDrawing:
    """A Kai glyph: the union of its strokes' filled outlines (a real brush shape, widths
    varying along and between strokes); truth: the dataset's medians run on to each outline's
    ends, junctions where three or more arms meet (widths from each stroke's own outline)."""
    import cv2

    from planners.ground_truth import densify, true_junctions
    from planners.stroke_bench import hanzi_strokes

    parts = hanzi_strokes(char, size)
    ink = np.zeros((size, size), bool)
    meds, widths = [], []
    for mask, med in parts:
        ink |= mask
        dt = cv2.distanceTransform(np.pad(mask, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
        m = densify(_extend_to_outline(densify(med), mask))
        rc = np.clip(np.round(m[:, ::-1]).astype(int), 0, size - 1)
        v = dt[rc[:, 0], rc[:, 1]]
        widths.append(float(max(2.0, 2.0 * np.median(v[v > 0]))) if (v > 0).any() else 2.0)
        meds.append(m)
    width = float(np.median(widths))
    gray = np.where(ink, 0, 255).astype(np.uint8)
    sd = SyntheticDrawing(gray, meds, true_junctions(meds, width), width, name=f"{char} (Kai)")
    sd.stroke_widths = np.array(widths)
    return sd


LINE_WIDTH_MM = (1.0, 3.0)
"""The thesis's line widths: each line drawing's median stroke width is drawn from this range."""
LINE_SHIFT_W = (0.0, 1.2)
"""Where a stroke end meets another stroke it is run on to that stroke's centreline and past it
by this many line widths: how a brush closes a box (the tune split: −0.35 to 1.0)."""


def _width_profile(med: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The brush width (2 × distance to the outline's edge) at each point of a median."""
    import cv2

    dt = cv2.distanceTransform(np.pad(mask, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    rc = np.clip(np.round(med[:, ::-1]).astype(int), 0, np.array(mask.shape) - 1)
    w = 2.0 * dt[rc[:, 0], rc[:, 1]]
    inside = w > 0
    if not inside.any():
        return np.full(len(med), 2.0)
    # points off the outline (a median's run-on end) take the nearest inside point's width
    idx = np.arange(len(med))
    near = np.interp(idx, idx[inside], idx[inside]).round().astype(int)
    return w[inside][np.searchsorted(idx[inside], near).clip(0, inside.sum() - 1)]


def _ray_hit(p: np.ndarray, d: np.ndarray, poly: np.ndarray, limit: float) -> float | None:
    """The distance along the ray p + u·d (u in (0, limit]) to where it first crosses
    ``poly``, or None."""
    a, b = poly[:-1], poly[1:]
    e = b - a
    den = d[0] * e[:, 1] - d[1] * e[:, 0]
    ok = np.abs(den) > 1e-12
    w = a - p
    u = np.where(ok, (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / np.where(ok, den, 1), np.inf)
    v = np.where(ok, (w[:, 0] * d[1] - w[:, 1] * d[0]) / np.where(ok, den, 1), -1)
    hit = ok & (u > 0) & (u <= limit) & (v >= 0) & (v <= 1)
    return float(u[hit].min()) if hit.any() else None


def _run_on(meds: list[np.ndarray], width: float, reach: float,
            rng: np.random.Generator) -> list[np.ndarray]:
    """Each median end within ``reach`` (the glyph's stroke width: their outlines touched) of
    another median, run on along the stroke's own direction (its last stretch before the
    end) across that median's centreline and past it by a random :data:`LINE_SHIFT_W` line
    widths (straight to the nearest point where the direction never crosses it). The end's
    last half ``reach`` (where a median curls into its outline's tip) is replaced by the run."""
    from planners.ground_truth import _nearest_on, densify

    out = [m.copy() for m in meds]
    for i in range(len(out)):
        for which in (0, -1):
            body = out[i] if which == -1 else out[i][::-1]
            if len(body) < 3:
                continue
            p = body[-1]
            best: tuple[float, np.ndarray | None] = (np.inf, None)
            best_j = -1
            for j, o in enumerate(out):
                if j != i and len(o) >= 2:
                    d, q = _nearest_on(o, p)
                    if d < best[0]:
                        best, best_j = (d, q), j
            if best[1] is None or best[0] > reach:
                continue
            q, o = best[1], out[best_j]
            far = np.nonzero(np.linalg.norm(body - p, axis=1) > 0.5 * reach)[0]
            trimmed = body[: far[-1] + 1] if len(far) >= 2 else body[:2]
            b = trimmed[-1]
            # on along the stroke's own direction (a stroke's last stretch, not its tip's
            # curl) to where it crosses the other median; straight to the nearest point else
            back = trimmed[np.nonzero(np.linalg.norm(trimmed - b, axis=1) > reach)[0]]
            a = back[-1] if len(back) else trimmed[0]
            t = b - a
            n = float(np.linalg.norm(t))
            u = _ray_hit(b, t / n, o, 2.0 * reach) if n > 1e-6 else None
            if u is None:
                t = q - b
                n = float(np.linalg.norm(t))
                if n < 1e-6:
                    continue
                u = n
            t = t / n
            target = b + t * (u + float(rng.uniform(*LINE_SHIFT_W)) * width)
            body = np.vstack([trimmed, densify(np.array([b, target]))[1:]])
            out[i] = densify(body if which == -1 else body[::-1])
    return out


def hanzi_line_drawing(char: str, rng: np.random.Generator, size: int = 580,
                       px_per_mm: float = 1 / 0.3) -> SyntheticDrawing:
    """A hanzi-writer-data character drawn as lines along its stroke medians, each line as
    wide as its brush stroke along it (the Kai outline's width profile, scaled so that the
    drawing's median width lies in :data:`LINE_WIDTH_MM`), ends run on to and past the strokes
    they touch (:data:`LINE_SHIFT_W`). Truth: the run-on medians and their junctions."""
    import cv2
    from scipy.spatial import cKDTree

    from planners.ground_truth import densify, true_junctions
    from planners.stroke_bench import hanzi_strokes

    check_unreserved(char, "hanzi line drawing")
    parts = hanzi_strokes(char, size)
    meds, profiles = [], []
    for mask, med in parts:
        m = densify(_extend_to_outline(densify(med), mask))
        meds.append(m)
        profiles.append(_width_profile(m, mask))
    width = float(rng.uniform(*LINE_WIDTH_MM)) * px_per_mm
    glyph_w = float(np.median(np.concatenate(profiles)))
    scale = width / glyph_w
    # an end within the glyph's stroke width of another median touched that stroke's outline
    strokes = _run_on(meds, width, glyph_w, rng)
    img = np.full((size, size), 255, np.uint8)
    widths = []
    for s, m, prof in zip(strokes, meds, profiles):
        # the width at each drawn point: the profile at the nearest point of the median
        w = np.clip(prof[cKDTree(m).query(s)[1]] * scale, max(2.0, 0.45 * width), 2.5 * width)
        widths.append(float(np.median(w)))
        for (x, y), wi in zip(s, w):
            cv2.circle(img, (int(round(x * 16)), int(round(y * 16))), int(round(wi * 8)), 0, -1,
                       cv2.LINE_AA, 4)
    sd = SyntheticDrawing(img, strokes, true_junctions(strokes, width), width,
                          name=f"{char} (lines, w={width:.1f})")
    sd.stroke_widths = np.array(widths)
    return sd


def line_corpus(split: str = "report", size: int = 580,
                chars: str | None = None) -> list[SyntheticDrawing]:
    """The hanzi-writer-data line drawings of a split, ``[]`` without the data.

    ``report``: :data:`LINE_REPORT_CHARS`, characters in no tune set. ``tune``:
    :data:`LINE_TUNE_CHARS` (another seed), characters in no report list, on which the corner
    rules were chosen. Each character draws from its own generator (seed, code point), so the
    first 33 tune characters render as they did before the tune set was enlarged.
    """
    from planners.stroke_bench import hanzi_data_dir

    if split not in SPLIT_SEEDS:
        raise ValueError(f"split: expected one of {sorted(SPLIT_SEEDS)}, got {split!r}")
    if hanzi_data_dir() is None:
        return []
    default = LINE_REPORT_CHARS if split == "report" else LINE_TUNE_CHARS
    chars = check_unreserved(chars if chars is not None else default, "line corpus")
    seed = 3 if split == "report" else 4
    return [hanzi_line_drawing(c, np.random.default_rng([seed, ord(c)]), size)
            for c in dict.fromkeys(chars)]


@dataclass
class Score:
    recovered: float  # fraction of true strokes recovered whole
    junction_recall: float
    junction_precision: float
    median_ms: float  # per drawing: the best of ``repeats`` timings, median over drawings
    n_strokes: int
    n_junctions: int
    worst_ms: float = 0.0  # the slowest drawing's best-of-``repeats`` time
    n_drawings: int = 0


def corpus(chars: str = CORPUS, size: int = 580, width: float = 8.0) -> list[SyntheticDrawing]:
    seen = []
    for c in check_unreserved(chars, "corpus"):
        if c not in seen:
            seen.append(c)
    return [kanji_drawing(c, size, width) for c in seen]


def split_corpus(split: str, size: int = 580, chars: str | None = None) -> list[SyntheticDrawing]:
    """The ``tune`` or ``report`` drawings (KanjiVG, varied renderings; see the module doc).

    Each character's rendering is drawn from its own generator (split seed, code point), so a
    subset of the characters renders the same as in the whole split.
    """
    if split not in SPLIT_SEEDS:
        raise ValueError(f"split: expected one of {sorted(SPLIT_SEEDS)}, got {split!r}")
    chars = chars if chars is not None else (TUNE_CHARS if split == "tune" else REPORT_CHARS)
    check_unreserved(chars, f"{split} corpus")
    seed = SPLIT_SEEDS[split]
    return [varied_kanji_drawing(c, np.random.default_rng([seed, ord(c)]), size)
            for c in dict.fromkeys(chars)]


def kai_corpus(split: str, size: int = 580, chars: str | None = None) -> list[SyntheticDrawing]:
    """The Kai glyphs of a split, or ``[]`` when hanzi-writer-data is not installed."""
    from planners.stroke_bench import hanzi_data_dir

    if split not in SPLIT_SEEDS:
        raise ValueError(f"split: expected one of {sorted(SPLIT_SEEDS)}, got {split!r}")
    if hanzi_data_dir() is None:
        return []
    chars = chars if chars is not None else (KAI_TUNE_CHARS if split == "tune" else KAI_REPORT_CHARS)
    check_unreserved(chars, f"Kai {split} corpus")
    return [kai_drawing(c, size) for c in dict.fromkeys(chars)]


def evaluate(items: list[SyntheticDrawing], config: ExtractConfig | None = None,
             naive: bool = False, repeats: int = 1) -> Score:
    """Score :func:`extract_plan` (or the naive baseline) on ``items``."""
    rec, jr, jp, times = [], [], [], []
    n_true = n_j = n_found = 0
    for sd in items:
        d = sd.drawing()
        best = np.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            if naive:
                strokes = skeleton_strokes(d, config)
                found = np.zeros((0, 2))
            else:
                plan = extract_plan(d, config)
                strokes = [s.points for s in plan.strokes]
                found = np.array([j.xy for j in plan.junctions if j.kind == "junction"])
            best = min(best, time.perf_counter() - t0)
        times.append(best * 1000)
        r = strokes_recovered(sd.strokes, strokes, sd.stroke_widths if sd.stroke_widths is not None
                              else sd.width)
        rec.append(r)
        n_true += len(sd.strokes)
        n_j += len(sd.junctions)
        if not naive:
            a, b = junction_recall(sd.junctions, found, sd.width)
            jr.append(a * len(sd.junctions))
            jp.append(b * len(found))
            n_found += len(found)
    allrec = np.concatenate(rec) if rec else np.zeros(0)
    return Score(
        recovered=float(allrec.mean()) if allrec.size else 0.0,
        junction_recall=float(sum(jr) / max(1, n_j)) if jr else float("nan"),
        junction_precision=float(sum(jp) / n_found) if n_found else (1.0 if jp else float("nan")),
        median_ms=float(np.median(times)) if times else 0.0,
        worst_ms=float(np.max(times)) if times else 0.0,
        n_drawings=len(items),
        n_strokes=n_true, n_junctions=n_j,
    )
