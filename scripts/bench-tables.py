#!/usr/bin/env python3
"""Rewrites the README's benchmark tables from criterion's output.

Each table sits between `<!-- bench:NAME -->` and `<!-- /bench:NAME -->` in the README and is
made anew from the medians criterion saved (target/criterion/**/new/estimates.json) and from
the run records scripts/bench.sh appends to target/criterion/wakey-runs.jsonl (when each
benchmark target ran, at which commit, under what load). A row whose benchmark has not run is
left out and named on stderr; a table none of whose benchmarks ran is kept as it was.
Only the standard library: `python3 scripts/bench-tables.py [--criterion DIR] [--check] README.md`.
"""

import argparse
import json
import re
import sys
from pathlib import Path

# The tables: which benchmark target each comes from, its caption, and its rows as
# (criterion id, label, frames to divide by for "a frame" or None, goal text).
TABLES = {
    "pipeline": {
        "bench": "pipeline",
        "caption": '"UIST" driven by the puppy sticker (20 frames of 256×256, the bundled sans font, '
        "default settings), each stage of `wakey::generate` and `wakey::export` "
        "(crates/wakey/benches/pipeline.rs)",
        "columns": ["stage", "per run", "a frame"],
        "rows": [
            ("pipeline/puppy-sticker-UIST-20frames/decode", "GIF decoding", 20, None),
            ("pipeline/puppy-sticker-UIST-20frames/track", "tracking (segmentation, placement, tracking, silhouette fit)", 20, None),
            ("pipeline/puppy-sticker-UIST-20frames/shape", "shaping", None, None),
            ("pipeline/puppy-sticker-UIST-20frames/align+optimise", "alignment + optimisation (all frames jointly, guards on)", 20, None),
            ("pipeline/puppy-sticker-UIST-20frames/render", "rendering", 20, None),
            ("pipeline/puppy-sticker-UIST-20frames/render+gif", "rendering + GIF encoding", 20, None),
            ("pipeline/puppy-sticker-UIST-20frames/svg", "animated SVG", 20, None),
            ("pipeline/puppy-sticker-UIST-20frames/end-to-end-gif", "end to end, GIF bytes to GIF bytes", 20, None),
        ],
    },
    "server": {
        "bench": "preview",
        "caption": "The server's preview path through its router, as the web app calls it, with the GIF "
        "tracked and the text shaped by a first request (crates/server/benches/preview.rs)",
        "columns": ["request", "median", "a frame", "goal"],
        "rows": [
            ("server/preview_full_hello_robot_akronim_8f", '"Hello\\nrobot" in Akronim, 8 frames: the full preview', 8, "≤ 100 ms"),
            ("server/preview_draft_hello_robot_akronim_8f", "the same, a draft (λ = 0, while a slider is dragged)", 8, "≤ 30 ms"),
            ("server/keypoint_edit_uist_akronim_20f", '"UIST" in Akronim, 20 frames: the re-solve after one dragged key point', 20, "≤ 16 ms"),
        ],
    },
    "crates": {
        "bench": ["deform", "render", "track"],
        "caption": "Per crate (crates/core/benches/deform.rs, crates/render/benches/render.rs, "
        "crates/motion/benches/track.rs)",
        "columns": ["benchmark", "median", "a frame", "goal"],
        "rows": [
            ("deform/align+laplacian_e2/2000", "alignment + Laplacian solve of one frame, 2,000 control points (the paper's per-frame method)", None, "≤ 1 ms"),
            ("deform/align+laplacian_e2/5000", "the same, 5,000 control points", None, ""),
            ("deform/word_default", "whole deformation, a 5-letter word over 20 frames, defaults", 20, "≤ 3 ms a frame"),
            ("deform/word_paper", "the same with the paper's settings", 20, ""),
            ("render_frame_512x256/mono_white", "rendering one 512×256 frame", None, ""),
            ("encode_gif_24_frames/mono_white", "GIF encoding, 24 frames of 512×256", 24, "render + encode ≤ 5 ms a frame"),
            ("track/jump_256x256_10kp", "tracking 10 key points, the synthetic jump (256×256)", "throughput", "≤ 10 ms a frame"),
        ],
    },
    "text": {
        "bench": "text",
        "caption": "The default deformation on real text in the paper's study font, Akronim "
        "(crates/core/benches/text.rs; the whole `deform()`, all frames)",
        "columns": ["case", "all frames", "a frame", "goal"],
        "rows": [
            ("text/hello_robot_akronim_8f", '"Hello\\nrobot", 8 frames, 2,383 control points', 8, "≤ 5 ms a frame"),
            ("text/uist_akronim_puppy_20f", '"UIST", the 20-frame puppy, 978 control points', 20, "≤ 3 ms a frame"),
            ("text/uist_akronim_puppy_200f", '"UIST", 200 frames', 200, "≤ 11× its 20 frames"),
            ("text/paragraph200_akronim_20f", "a 192-character paragraph, 20 frames", 20, "≤ 40 ms a frame"),
            ("text/paragraph400_akronim_20f", "the paragraph twice as long", 20, "≤ 2.3× the 192 characters"),
        ],
    },
}


def fmt_ns(ns):
    """A duration in the README's style: 3 significant figures, in µs, ms or s."""
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            v = ns / scale
            break
    else:
        unit, v = "ns", ns
    digits = 0 if v >= 100 else 1 if v >= 10 else 2
    return f"{v:.{digits}f} {unit}"


def load_estimates(root, baseline):
    """Criterion's medians (ns) by full id, from every `<id>/<baseline>/` directory."""
    out = {}
    for bench in root.glob(f"**/{baseline}/benchmark.json"):
        meta = json.loads(bench.read_text())
        est = bench.with_name("estimates.json")
        if not est.exists():
            continue
        median = json.loads(est.read_text())["median"]["point_estimate"]
        thr = meta.get("throughput") or {}
        out[meta["full_id"]] = (median, thr.get("Elements"), est.stat().st_mtime)
    return out


def last_runs(root):
    """The last run of each benchmark target, and (under "saved:NAME") the last run that
    saved baseline NAME."""
    runs = {}
    path = root / "wakey-runs.jsonl"
    if path.exists():
        for line in path.read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                args = r.get("args", "")
                if args.startswith("--save-baseline"):
                    runs.setdefault(f"saved:{args.split()[-1]}", {})[r["bench"]] = r
                else:
                    runs[r["bench"]] = r
    return runs


def when(runs, benches):
    """'at abc1234, 2026-12-22 20:48–20:50 UTC, load 1.7–2.9 on 2 cores', over the runs."""
    rs = [runs[b] for b in benches if b in runs]
    if not rs:
        return "when and under what load unrecorded (run scripts/bench.sh)"
    start = min(r["started"] for r in rs)
    end = max(r["ended"] for r in rs)
    loads = [r["load_start"] for r in rs] + [r["load_end"] for r in rs]
    commits = sorted({r["commit"] for r in rs})
    day = start[:10]
    span = (
        f"{day} {start[11:16]}–{end[11:16]} UTC"
        if end[:10] == day
        else f"{day} {start[11:16]} – {end[:10]} {end[11:16]} UTC"
    )
    lo, hi = min(loads), max(loads)
    load = f"{lo:.1f}" if abs(hi - lo) < 0.05 else f"{lo:.1f}–{hi:.1f}"
    return f"at {', '.join(commits)}, {span}, load {load} on {rs[0]['cores']} cores"


def table(name, spec, est, root, runs):
    benches = spec["bench"] if isinstance(spec["bench"], list) else [spec["bench"]]
    # The "before" column: the baseline this table's last runs compared against, if any.
    args = {runs[b].get("args", "") for b in benches if b in runs}
    base_names = sorted({x.split()[-1] for x in args if x.startswith("--baseline")})
    base = {}
    for b in base_names:
        base.update(load_estimates(root, b))
    rows, missing = [], []
    has_base = any(r[0] in base for r in spec["rows"])
    for cid, label, frames, goal in spec["rows"]:
        if cid not in est:
            missing.append(cid)
            continue
        ns, elements, _ = est[cid]
        per = frames if isinstance(frames, int) else elements if frames == "throughput" else None
        cells = [label, fmt_ns(ns), fmt_ns(ns / per) if per else "—"]
        if has_base:
            if cid in base:
                cells += [fmt_ns(base[cid][0]), f"{base[cid][0] / ns:.2f}×"]
            else:
                cells += ["—", "—"]
        if "goal" in spec["columns"]:
            cells.append(goal or "")
        rows.append(cells)
    for m in missing:
        print(f"bench-tables: {name}: no median for {m}; its row is left out", file=sys.stderr)
    if not rows:
        return None
    cols = spec["columns"][:3] + (["before", "speed-up"] if has_base else []) + spec["columns"][3:]
    align = ["---"] + ["---:"] * (len(cols) - 1 - ("goal" in cols)) + (["---"] if "goal" in cols else [])
    basenote = ""
    if has_base:
        saved = [f"{n} ({when(runs.get(f'saved:{n}', {}), benches)})" for n in base_names]
        basenote = f'; "before" is criterion baseline {", ".join(saved)}'
    lines = [
        f"{spec['caption']}. Criterion medians, {when(runs, benches)}{basenote}; "
        f"made by `scripts/bench.sh {' '.join(benches)}`:",
        "",
        "| " + " | ".join(cols) + " |",
        "| " + " | ".join(align) + " |",
    ]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("readme", type=Path)
    ap.add_argument("--criterion", type=Path, default=Path("target/criterion"))
    ap.add_argument("--check", action="store_true", help="exit 1 if the README would change")
    a = ap.parse_args()
    text = a.readme.read_text()
    est = load_estimates(a.criterion, "new")
    runs = last_runs(a.criterion)
    new = text
    for name, spec in TABLES.items():
        pat = re.compile(rf"(<!-- bench:{name} -->\n)(.*?)(<!-- /bench:{name} -->)", re.S)
        if not pat.search(new):
            print(f"bench-tables: {a.readme} has no bench:{name} block", file=sys.stderr)
            continue
        body = table(name, spec, est, a.criterion, runs)
        if body is None:
            print(f"bench-tables: {name}: nothing measured; the table is kept as it was", file=sys.stderr)
            continue
        new = pat.sub(lambda m: m.group(1) + body + "\n" + m.group(3), new)
    if a.check:
        sys.exit(0 if new == text else 1)
    if new != text:
        a.readme.write_text(new)
        print(f"bench-tables: rewrote the tables of {a.readme}", file=sys.stderr)


if __name__ == "__main__":
    main()
