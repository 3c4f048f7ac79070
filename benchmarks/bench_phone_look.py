"""Float and pile scenes through a phone's look: the same ray-traced scenes, processed as phones process photos.

For each scene folder given (a float or pile photo scene with ``truth.json``, e.g. the ray-traced ones of
``bench_coverage.py --raytraced``), writes three variants into ``--work``:

* ``sharp``: an unsharp mask (amount 1.0, sigma 1.2 px), JPEG quality 80;
* ``look``: a brighter tone curve (gamma 0.85), a warm white balance (red x 1.08, blue x 0.92),
  vignetting (25 % darker in the corners), sensor noise (sigma 4 levels), JPEG 85;
* ``phone``: ``look``, then the phone's denoising (bilateral filter) and sharpening (0.7, sigma 1 px),
  JPEG 70;

analyses each (``pipeline.core.analysis.analyze``) and writes ``results/bench/phone_look.csv`` (``--name``):
one row per measured quantity (float: each berry's h/R, matched to the truth by x; pile: :data:`PILE_Q`) with
its quoted error, the truth and z, or per refused scene its one-line error, and prints per kind and variant
the values measured, the scenes refused, rms z, the share with |z| <= 2 and the largest |z|.

    python benchmarks/bench_phone_look.py SCENE [SCENE ...] [--work DIR] [--variants sharp look phone] [--name NAME]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.core.analysis import analyze  # noqa: E402
from pipeline.core.errors import CranberryError  # noqa: E402

OUT = ROOT / "results" / "bench"


def unsharp(img: np.ndarray, amount: float, sigma: float) -> np.ndarray:
    """img + amount (img - blur(img, sigma px)), float32 BGR."""
    return img + amount * (img - cv2.GaussianBlur(img, (0, 0), sigma))


def phone_tone(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Gamma 0.85, warm white balance, 25 % corner vignetting and sensor noise (sigma 4 levels) of a BGR image."""
    h, w = img.shape[:2]
    f = (np.clip(img, 0, 255) / 255.0) ** 0.85 * np.array([0.92, 1.0, 1.08], np.float32)
    yy, xx = np.mgrid[0:h, 0:w]
    r2 = ((xx - w / 2) ** 2 + (yy - h / 2) ** 2) / (0.25 * (w * w + h * h))
    return (f * (1 - 0.25 * r2)[..., None] * 255 + rng.normal(0, 4.0, f.shape)).astype(np.float32)


def denoise(img: np.ndarray) -> np.ndarray:
    """A phone's edge-preserving denoising: bilateral filter (5 px, 25 levels, 3 px)."""
    return cv2.bilateralFilter(np.clip(img, 0, 255).astype(np.uint8), 5, 25, 3).astype(np.float32)


#: the photo suffixes whose scenes get variants (videos are left out)
PHOTOS = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".bmp")
#: variant -> (transform of a float32 BGR image, JPEG quality)
VARIANTS = {
    "sharp": (lambda im, rng: unsharp(im, 1.0, 1.2), 80),
    "look": (phone_tone, 85),
    "phone": (lambda im, rng: unsharp(denoise(phone_tone(im, rng)), 0.7, 1.0), 70),
}


def make_variant(src: Path, work: Path, name: str, seed: int) -> Path:
    """Scene folder ``work/<src name>-<name>``: ``src``'s photo through the variant, as photo.jpg."""
    scene = yaml.safe_load((src / "scene.yaml").read_text())
    img = cv2.imread(str(src / scene["media"])).astype(np.float32)
    transform, quality = VARIANTS[name]
    out = work / f"{src.name}-{name}"
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    res = np.clip(transform(img, np.random.default_rng(seed)), 0, 255).astype(np.uint8)
    cv2.imwrite(str(out / "photo.jpg"), res, [cv2.IMWRITE_JPEG_QUALITY, quality])
    scene["media"] = "photo.jpg"
    (out / "scene.yaml").write_text(yaml.safe_dump(scene))
    shutil.copy(src / "truth.json", out / "truth.json")
    return out


#: pile quantities compared with the truth (measurement key, truth key)
PILE_Q = (("angle_deg", "angle_deg"), ("left_deg", "left_deg"), ("right_deg", "right_deg"), ("height_px", "height_px"))


def rows_of(folder: Path, variant: str, work: Path) -> list[dict]:
    """Measured quantities against the truth, or one row with the scene's error: float, each berry's h/R
    (matched to the truth's by x); pile, :data:`PILE_Q`."""
    truth = json.loads((folder / "truth.json").read_text())
    spec = truth.get("spec")
    base = {
        "scene": folder.name,
        "variant": variant,
        "kind": truth["kind"],
        "camera_height_m": spec.get("camera_height_m") if isinstance(spec, dict) else None,
        "n_true": len(truth.get("berries", [])) or 1,
    }
    try:
        m = analyze(folder, work / f"{folder.name}-out")
    except CranberryError as e:
        return [{**base, "error": str(e)}]
    if truth["kind"] == "pile":
        pairs = [(k, m.get(k), m.get(f"{k}_err"), truth.get(tk)) for k, tk in PILE_Q]
    else:
        pairs = []
        for b in m["berries"]:
            t = min(truth["berries"], key=lambda q: abs(q["x_px"] - b["x_px"]))
            pairs.append((f"h_over_R[{b['x_px']:.0f}]", b["h_over_R"], b["h_over_R_err"], t["h_over_R"]))
    return [
        {**base, "quantity": q, "measured": v, "quoted_err": e, "truth": t, "z": (v - t) / e}
        for q, v, e, t in pairs
        if v is not None and e and t is not None
    ]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenes", nargs="+", type=Path)
    ap.add_argument("--work", type=Path, default=None)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--name", default="phone_look", help="the table: results/bench/NAME.csv")
    args = ap.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="phone_look_"))
    rows = []
    for i, src in enumerate(args.scenes):
        media = yaml.safe_load((src / "scene.yaml").read_text())["media"]
        if Path(media).suffix.lower() not in PHOTOS:
            print(f"{src.name}: {media} is no photo, left out", flush=True)
            continue
        for name in args.variants:
            rows += rows_of(make_variant(src, work, name, i), name, work)
            print(f"{src.name} {name}: {sum(1 for r in rows if r['scene'] == src.name + '-' + name)} rows", flush=True)
    table = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    table.to_csv(OUT / f"{args.name}.csv", index=False)
    for (kind, name), g in table.groupby(["kind", "variant"]):
        z = g["z"].dropna() if "z" in g else pd.Series(dtype=float)
        scenes = g.drop_duplicates("scene")
        refused = int(g["error"].notna().sum()) if "error" in g else 0
        print(
            f"{kind} {name}: {len(z)} values ({int(scenes['n_true'].sum())} berries or heaps in {len(scenes)} scenes),"
            f" {refused} scenes refused; rms z {np.sqrt(np.mean(z**2)):.2f}, |z| <= 2 {np.mean(np.abs(z) <= 2):.0%},"
            f" max |z| {np.abs(z).max():.1f}"
        )


if __name__ == "__main__":
    main()
