#!/usr/bin/env python3
"""Tables (Markdown) and combined contact sheets for scripts/studies/run.sh. Standard library only;
the combined images need Pillow and are skipped without it."""
import json
import sys
from pathlib import Path

out = Path(sys.argv[1])


def summary(name):
    r = json.loads((out / f"{name}.eval.json").read_text())
    frames = r["frames"]
    ocr = [f["ocr"] for f in frames if f.get("ocr") is not None]
    rest = r.get("rest_ocr")
    return {
        "iou": sum(f["shape_iou_mean"] for f in frames) / len(frames),
        "iou_worst": min(f["shape_iou_worst"] for f in frames),
        "invalid": sum(1 for f in frames if f["defects"] > 0),
        "frames": len(frames),
        "ocr_mean": sum(ocr) / len(ocr) if ocr else None,
        "ocr_worst": min(ocr) if ocr else None,
        "rest_ocr": rest,
        "motion": r["motion_ratio"],
        "jerk": r["jerk"],
    }


def fmt(v, d=3):
    return "–" if v is None else f"{v:.{d}f}"


lines = ["## Figure 4: α against legibility", "",
         "| text | α | OCR mean | OCR worst | rest OCR | glyph IoU | worst | invalid frames | motion kept | jerk |",
         "|---|---|---|---|---|---|---|---|---|---|"]
for text in ["sleepy", "thanks", "wakey"]:
    for alpha in [0, 2, 4]:
        s = summary(f"fig4-{text}-a{alpha}")
        lines.append(f"| {text} | {alpha} | {fmt(s['ocr_mean'])} | {fmt(s['ocr_worst'])} | {fmt(s['rest_ocr'])} | "
                     f"{fmt(s['iou'])} | {fmt(s['iou_worst'])} | {s['invalid']}/{s['frames']} | {fmt(s['motion'])} | "
                     f"{fmt(s['jerk'], 2)} |")

lines += ["", "## Typefaces", "",
          "| class | typeface | avg. control points per letter (a–z) | OCR mean | OCR worst | glyph IoU | worst | invalid frames |",
          "|---|---|---|---|---|---|---|---|"]
faces = [l.split("|") for l in (out / "typefaces.list").read_text().splitlines() if l]
for cls, name, slug in faces:
    alphabet = json.loads((out / f"type-{slug}-alphabet.json").read_text())["animation"]["outline"]
    per_letter = len(alphabet["points"]) / max(1, len(alphabet["parts"]))
    s = summary(f"type-{slug}")
    lines.append(f"| {cls} | {name} | {per_letter:.1f} | {fmt(s['ocr_mean'])} | {fmt(s['ocr_worst'])} | "
                 f"{fmt(s['iou'])} | {fmt(s['iou_worst'])} | {s['invalid']}/{s['frames']} |")

table = "\n".join(lines) + "\n"
(out / "studies.md").write_text(table)
print(table)

try:
    from PIL import Image, ImageDraw
except ImportError:
    print("(no Pillow: combined sheets skipped)")
    sys.exit(0)


def first_row(name):
    """The contact sheet's first row (5 frames to a row, as `wakey render -o x.png` lays them out)."""
    im = Image.open(out / f"{name}.png").convert("RGB")
    rows = -(-summary(name)["frames"] // 5)
    return im.crop((0, 0, im.width, im.height // rows))


def stack(names, labels, path, crop=False):
    ims = [first_row(n) if crop else Image.open(out / f"{n}.png").convert("RGB") for n in names]
    w = max(i.width for i in ims)
    label_h = 18
    h = sum(i.height + label_h for i in ims)
    sheet = Image.new("RGB", (w, h), "white")
    d = ImageDraw.Draw(sheet)
    y = 0
    for im, label in zip(ims, labels):
        d.text((4, y + 3), label, fill=(90, 90, 90))
        sheet.paste(im, (0, y + label_h))
        y += im.height + label_h
    sheet.save(path)


for text in ["sleepy", "thanks", "wakey"]:
    stack([f"fig4-{text}-a{a}" for a in [0, 2, 4]], [f"{text}, alpha = {a}" for a in [0, 2, 4]],
          out / f"fig4-{text}.png")
stack([f"type-{slug}" for _, _, slug in faces], [f"{name} ({cls})" for cls, name, _ in faces], out / "typefaces.png",
      crop=True)
print(f"sheets in {out}/")
