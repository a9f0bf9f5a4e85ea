#!/usr/bin/env bash
# Issue #4's bars on every driving GIF × "UIST", "wakey", "Hello" at default settings:
# OCR accuracy (worst frame against the rest text's, and the mean; and the same against
# each frame's posed rest, the undeformed text moved like the frame), invalid frames.
#   scripts/studies/legibility.sh [folder of GIFs]     # default ../shared/data/driving
#   OUT=out/studies/cap008 ANIMATE_ARGS="--max-distortion 0.08" scripts/studies/legibility.sh
#   REPORT_ONLY=1 OUT=out/studies/s6 scripts/studies/legibility.sh   # the table again, from $OUT
# Writes $OUT.md (default out/studies/legibility.md). Needs tesseract and python3.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-out/studies/legibility}
mkdir -p "$OUT"
WAKEY=${WAKEY:-target/release/wakey}
[ -x "$WAKEY" ] || [ -n "${REPORT_ONLY:-}" ] || cargo build --release --locked -p wakey-cli
DIR=${1:-../shared/data/driving}
for gif in "$DIR"/*.gif; do
  [ -n "${REPORT_ONLY:-}" ] && break
  name=$(basename "$gif" .gif)
  for text in UIST wakey Hello; do
    "$WAKEY" -q animate --gif "$gif" --text "$text" ${ANIMATE_ARGS:-} -o "$OUT/$name-$text.json" >/dev/null
    "$WAKEY" -q eval "$OUT/$name-$text.json" --json > "$OUT/$name-$text.eval.json"
  done
done
python3 - "$OUT" <<'PY'
import json, sys
from pathlib import Path
out = Path(sys.argv[1])
rows = []
ceiling = []
for f in sorted(out.glob("*.eval.json")):
    r = json.loads(f.read_text())
    ocr = [x["ocr"] for x in r["frames"]]
    rest = r["rest_ocr"]
    # Each frame against its posed rest: the undeformed text moved, turned and scaled
    # like the frame (wakey eval), capped at 1; 1 where the posed rest read nothing.
    posed = [min(1.0, x["ocr"] / x["ocr_posed"]) if x.get("ocr_posed") else 1.0 for x in r["frames"]]
    rows.append((f.name[:-len(".eval.json")], rest, sum(ocr) / len(ocr), min(ocr),
                 sum(1 for x in r["frames"] if x["defects"] > 0), len(ocr),
                 sum(posed) / len(posed), min(posed)))
    # The ceiling: the posed rest itself (no deformation, only the frame's pose) against
    # the rest text, as the bars score the frames.
    pr = [x.get("ocr_posed") or 0.0 for x in r["frames"]]
    ceiling.append((sum(pr) / len(pr) / rest if rest else float("nan"), min(pr) / rest if rest else float("nan")))
def rel(v, rest):
    return v / rest if rest else float("nan")
mean_rel = [rel(m, r) for _, r, m, _, _, _, _, _ in rows]
worst_rel = [rel(w, r) for _, r, _, w, _, _, _, _ in rows]
posed_mean = [r[6] for r in rows]
posed_worst = [r[7] for r in rows]
lines = ["| run | rest OCR | mean OCR | worst frame | mean / rest | worst / rest | mean / posed | worst / posed | invalid frames |",
         "|---|---|---|---|---|---|---|---|---|"]
for (name, rest, m, w, bad, n, pm, pw), mr, wr in zip(rows, mean_rel, worst_rel):
    lines.append(f"| {name} | {rest:.3f} | {m:.3f} | {w:.3f} | {mr:.3f} | {wr:.3f} | {pm:.3f} | {pw:.3f} | {bad}/{n} |")
n = len(rows)
ok_mean = sum(1 for v in mean_rel if v >= 0.97)
ok_worst = sum(1 for v in worst_rel if v >= 0.9)
ok_pmean = sum(1 for v in posed_mean if v >= 0.97)
ok_pworst = sum(1 for v in posed_worst if v >= 0.9)
summary = (f"{n} runs. Against the rest text: mean OCR ≥ 0.97 × rest in {ok_mean}/{n} runs; worst frame ≥ 0.9 × rest in "
           f"{ok_worst}/{n}; mean of mean/rest {sum(mean_rel)/n:.3f}, mean of worst/rest {sum(worst_rel)/n:.3f}, "
           f"lowest worst/rest {min(worst_rel):.3f}.\n\n"
           f"Against each frame's posed rest: mean ≥ 0.97 in {ok_pmean}/{n} runs; worst frame ≥ 0.9 in {ok_pworst}/{n}; "
           f"mean of means {sum(posed_mean)/n:.3f}, mean of worsts {sum(posed_worst)/n:.3f}, lowest {min(posed_worst):.3f}.\n\n"
           f"The posed rest itself (the undeformed text only moved, turned and scaled like each frame) against the "
           f"rest text: mean ≥ 0.97 in {sum(1 for m, _ in ceiling if m >= 0.97)}/{n} runs; worst frame ≥ 0.9 in "
           f"{sum(1 for _, w in ceiling if w >= 0.9)}/{n}; mean of means {sum(m for m, _ in ceiling)/n:.3f}, "
           f"mean of worsts {sum(w for _, w in ceiling)/n:.3f}, lowest {min(w for _, w in ceiling):.3f}.\n\n"
           f"Invalid frames: {sum(r[4] for r in rows)} of {sum(r[5] for r in rows)}.")
text = summary + "\n\n" + "\n".join(lines) + "\n"
(out.parent / (out.name + ".md")).write_text(text)
print(text)
PY
