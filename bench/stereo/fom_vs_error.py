#!/usr/bin/python3
"""Do the per-stage figures of merit in fom.jsonl predict a stereo pipeline's failed frames?

For each shipped pipeline on the KITTI clips kitti01 and kitti06 this joins every frame's figures of merit
(fom.jsonl, frame k) with the error of the step that frame estimated (frame k-1 -> k against ground truth) and
reports, per figure: Spearman's rank correlation with the step's translation and rotation errors, the ROC AUC of
the figure as a detector of failed steps, and the precision / recall of a threshold chosen on one clip and applied
to the other. Prints a Markdown table and writes it (fom_vs_error.md), a per-frame CSV and a PNG scatter to --out.

Step error as registration/src/trajectory_eval.cpp's RPE (Sturm et al. 2012, delta 1):
E = (G_{k-1}^-1 G_k)^-1 (P_{k-1}^-1 P_k); translation error |t(E)| [m], rotation error = angle of R(E) [deg].
A step FAILED when |t(E)| > 10 % of the ground-truth step or angle(E) > 0.5 deg (see --fail-* and RESULTS.md).

  /usr/bin/python3 bench/stereo/fom_vs_error.py --voxfuse build/cli/voxfuse --runs /tmp/fom_runs --out /tmp/fom
  (runs the 14 pipelines once, about 2 min; later calls read the saved outputs in --runs; --rerun runs again)
"""
import argparse
import csv
import json
import os
import struct
import subprocess
import sys
import zlib

import numpy as np

PIPELINES = ["SdfTrackingFromStereo", "DenseRegistrationFromStereo", "RegistrationFromStereo",
             "SparseRegistrationFromStereo", "ReconstructionFromStereo", "EstimationFromStereo",
             "AdjustmentFromStereo"]
CLIPS = ["kitti01", "kitti06"]

# Which way a figure points to trouble, fixed from its meaning before looking at any result (+1: a high value is
# bad, -1: a low value is bad), so the AUC is not flattered by picking the better side on the data. The first
# matching rule wins; a figure with no rule is reported with direction '?' and scored as +1.
DIRECTION_RULES = [
    ("prediction_miss", +1), ("seconds", +1), ("iterations", +1), ("rmse", +1), ("distance", +1), ("sdf", +1), ("cost", +1),
    ("gated", +1), ("fraction", -1), ("percent", -1), ("inlier", -1), ("matches", -1), ("count", -1),
    ("points", -1), ("pixels", -1), ("voxel_updates", -1), ("keypoints", -1), ("descriptors", -1),
    ("confidence", -1), ("constraints", -1), ("candidates", -1), ("success", -1), ("converged", -1),
    ("tracked", -1), ("response", -1), ("coarse_used", -1),
]


def direction(name):
    for key, sign in DIRECTION_RULES:
        if key in name:
            return sign
    return 0


# ----------------------------------------------------------------------------------------------------------- data

def read_kitti_poses(path):
    try:
        rows = np.loadtxt(path, ndmin=2)
    except (OSError, ValueError) as e:
        sys.exit(f"{path}: cannot read KITTI poses ({e})")
    if rows.shape[1] != 12:
        sys.exit(f"{path}: expected 12 numbers per line, got {rows.shape[1]}")
    T = np.tile(np.eye(4), (len(rows), 1, 1))
    T[:, :3, :] = rows.reshape(-1, 3, 4)
    return T


def rotation_angle_deg(R):
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))))


def step_errors(estimate, truth):
    """Per step k-1 -> k (k >= 1): translation error [m], GT step length [m], rotation error [deg]."""
    out = []
    for k in range(1, len(truth)):
        rel_gt = np.linalg.inv(truth[k - 1]) @ truth[k]
        rel_est = np.linalg.inv(estimate[k - 1]) @ estimate[k]
        E = np.linalg.inv(rel_gt) @ rel_est
        out.append((float(np.linalg.norm(E[:3, 3])), float(np.linalg.norm(rel_gt[:3, 3])),
                    rotation_angle_deg(E[:3, :3])))
    return out


def read_fom(path):
    """frame -> {"stage.key": float}; booleans become 0/1."""
    frames = {}
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                d = json.loads(line)
            except json.JSONDecodeError as e:
                sys.exit(f"{path}:{n}: not JSON ({e})")
            flat = {"tracked": float(d.get("tracked", True))}
            for stage, figures in d.items():
                if isinstance(figures, dict):
                    for key, value in figures.items():
                        if isinstance(value, (bool, int, float)):
                            flat[f"{stage}.{key}"] = float(value)
            if "frame" not in d:
                sys.exit(f"{path}:{n}: no \"frame\" field")
            frames[int(d["frame"])] = flat
    return frames


def run_pipeline(voxfuse, clip_dir, pipeline, out_dir, threads, offset):
    os.makedirs(out_dir, exist_ok=True)
    cmd = [voxfuse, "stereo", "--kitti", clip_dir, "--pipeline", pipeline, "--out", out_dir, "--json",
           "--threads", str(threads), "--disparity-offset", offset]
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    tmp = os.path.join(out_dir, "summary.json.tmp")
    with open(tmp, "w") as f:
        f.write(r.stdout)
    os.replace(tmp, os.path.join(out_dir, "summary.json"))


def load(args):
    """List of per-frame records: clip, pipeline, frame, errors, failed, figures."""
    records = []
    for clip in CLIPS:
        clip_dir = os.path.join(args.data, f"stereo_vo_{clip}")
        truth = read_kitti_poses(os.path.join(clip_dir, "poses.txt"))
        for pipeline in PIPELINES:
            run_dir = os.path.join(args.runs, clip, pipeline)
            have = all(os.path.exists(os.path.join(run_dir, f)) for f in ("poses.txt", "fom.jsonl"))
            if args.rerun or not have:
                if not args.voxfuse:
                    sys.exit(f"{run_dir}: no poses.txt / fom.jsonl; give --voxfuse to run the pipeline")
                print(f"running {pipeline} on {clip}", file=sys.stderr)
                run_pipeline(args.voxfuse, clip_dir, pipeline, run_dir, args.threads, args.disparity_offset)
            estimate = read_kitti_poses(os.path.join(run_dir, "poses.txt"))
            if len(estimate) != len(truth):
                sys.exit(f"{run_dir}/poses.txt: {len(estimate)} poses, ground truth has {len(truth)}")
            fom = read_fom(os.path.join(run_dir, "fom.jsonl"))
            for k, (t_err, step, r_err) in enumerate(step_errors(estimate, truth), 1):
                if k not in fom:
                    sys.exit(f"{run_dir}/fom.jsonl: no line for frame {k}")
                failed = t_err > args.fail_translation * step or r_err > args.fail_rotation_deg
                records.append(dict(clip=clip, pipeline=pipeline, frame=k, t_err=t_err, t_rel=t_err / step,
                                    r_err=r_err, failed=failed, fom=fom[k]))
    return records


def add_jumps(records, names, history=3):
    """A figure relative to its own recent past: x_k / median(x over the previous `history` frames, frame >= 1),
    which a run-time monitor can compute (causal) and which cancels a slow change of scene along the clip.
    Stored as "jump.NAME" for frames k >= 2."""
    for clip in CLIPS:
        for pipeline in PIPELINES:
            g = sorted((r for r in records if r["clip"] == clip and r["pipeline"] == pipeline),
                       key=lambda r: r["frame"])
            for i, r in enumerate(g):
                for name in names:
                    past = [q["fom"][name] for q in g[max(0, i - history):i] if name in q["fom"]]
                    if name in r["fom"] and past and np.median(past) != 0:
                        r["fom"]["jump." + name] = r["fom"][name] / float(np.median(past))


# ------------------------------------------------------------------------------------------------------ statistics

def ranks(x):
    """Ranks 1..n, ties share their mean rank."""
    x = np.asarray(x, float)
    order = np.argsort(x, kind="mergesort")
    r = np.empty(len(x))
    sx = x[order]
    i = 0
    while i < len(x):
        j = i
        while j + 1 < len(x) and sx[j + 1] == sx[i]:
            j += 1
        r[order[i:j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    return r


def spearman(x, y):
    rx, ry = ranks(x), ranks(y)
    if np.std(rx) == 0 or np.std(ry) == 0:
        return float("nan")
    return float(np.corrcoef(rx, ry)[0, 1])


def auc(score, failed):
    """P(score of a failed step > score of a good one), ties count half (Mann-Whitney)."""
    score, failed = np.asarray(score, float), np.asarray(failed, bool)
    pos, neg = score[failed], score[~failed]
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    greater = (pos[:, None] > neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum()
    return float(greater / (len(pos) * len(neg)))


def auc_p_value(score, failed, permutations=2000, seed=13):
    """One-sided permutation p-value of the AUC (labels shuffled, fixed seed): how often chance does as well."""
    score, failed = np.asarray(score, float), np.asarray(failed, bool)
    observed = auc(score, failed)
    if observed != observed:
        return float("nan")
    rng = np.random.default_rng(seed)
    hits = sum(auc(score, rng.permutation(failed)) >= observed - 1e-12 for _ in range(permutations))
    return (hits + 1) / (permutations + 1)


def choose_threshold(score, failed):
    """Flag a step when score >= threshold. With both classes: the threshold maximising Youden's J (TPR - FPR;
    ties: the fewest flags). With good steps only: just beyond the worst good step (no false alarm there)."""
    score, failed = np.asarray(score, float), np.asarray(failed, bool)
    if not failed.any():
        above = score[score > score.max()]
        return np.nextafter(score.max(), np.inf) if len(above) == 0 else above.min()
    if failed.all():
        return score.min()
    best, best_j = None, -2.0
    for t in sorted(set(score.tolist()), reverse=True):
        flag = score >= t
        j = flag[failed].mean() - flag[~failed].mean()
        if j > best_j + 1e-12:
            best, best_j = t, j
    return best


def precision_recall(score, failed, threshold):
    flag = np.asarray(score) >= threshold
    failed = np.asarray(failed, bool)
    tp, fp = int((flag & failed).sum()), int((flag & ~failed).sum())
    return tp, fp, int(failed.sum())


def analyse(records, group_name, group):
    """One row per figure of merit of the records in `group` (all must carry it)."""
    names = sorted(set.intersection(*[set(r["fom"]) for r in group]))
    rows = []
    for name in names:
        x = np.array([r["fom"][name] for r in group])
        sign = direction(name)
        score = x * (sign if sign else 1)
        failed = np.array([r["failed"] for r in group])
        clip = np.array([r["clip"] for r in group])
        row = dict(group=group_name, fom=name, sign=sign, constant=bool(np.all(x == x[0])),
                   failures=int(failed.sum()), steps=len(group))
        for c in CLIPS:  # within a clip: the clips differ in scene, so a pooled rank mostly ranks the clips
            sel = clip == c
            row[f"rho_t_{c}"] = spearman(score[sel], [r["t_err"] for r, s in zip(group, sel) if s])
            row[f"rho_r_{c}"] = spearman(score[sel], [r["r_err"] for r, s in zip(group, sel) if s])
        row.update(
                   auc=auc(score, failed), auc01=auc(score[clip == "kitti01"], failed[clip == "kitti01"]),
                   p01=auc_p_value(score[clip == "kitti01"], failed[clip == "kitti01"]),
                   rho_frame01=spearman(score[clip == "kitti01"],
                                        [r["frame"] for r in group if r["clip"] == "kitti01"]))
        for train, test in (("kitti06", "kitti01"), ("kitti01", "kitti06")):
            tr, te = clip == train, clip == test
            thr = choose_threshold(score[tr], failed[tr])
            row[f"{train}->{test}"] = precision_recall(score[te], failed[te], thr) + (int(te.sum()),)
            row[f"thr_{train}"] = thr * (sign if sign else 1)
        rows.append(row)
    return rows


# -------------------------------------------------------------------------------------------------------- output

def fmt(v, digits=2):
    return "-" if v != v else f"{v:.{digits}f}"


def pr_text(tp, fp, positives, steps):
    precision = "-" if tp + fp == 0 else f"{tp / (tp + fp):.2f}"
    recall = "-" if positives == 0 else f"{tp / positives:.2f}"
    return f"{precision} / {recall} ({tp}+{fp} of {positives})"


def table(rows):
    head = ("| pipeline | figure of merit | bad when | AUC kitti01 (p) | rho t / rot err kitti01 | rho frame kitti01 "
            "| rho t / rot err kitti06 | AUC both clips | thr. kitti06 -> kitti01: P / R (TP+FP of failed) "
            "| thr. kitti01 -> kitti06: flagged |\n|---|---|:-:|---:|---:|---:|---:|---:|---|---:|\n")
    lines = []
    for r in rows:
        sign = {1: "high", -1: "low", 0: "?"}[r["sign"]]
        if r["constant"]:
            lines.append(f"| {r['group']} | `{r['fom']}` | {sign} | constant | | | | | | |")
            continue
        tp, fp, pos, steps = r["kitti01->kitti06"]
        flagged = f"{fp} of {steps}" if pos == 0 else pr_text(tp, fp, pos, steps)
        p01 = "" if r["p01"] != r["p01"] else f" ({r['p01']:.2f})"
        lines.append(f"| {r['group']} | `{r['fom']}` | {sign} | {fmt(r['auc01'])}{p01} | "
                     f"{fmt(r['rho_t_kitti01'])} / {fmt(r['rho_r_kitti01'])} | {fmt(r['rho_frame01'])} | "
                     f"{fmt(r['rho_t_kitti06'])} / {fmt(r['rho_r_kitti06'])} | {fmt(r['auc'])} | "
                     f"{pr_text(*r['kitti06->kitti01'])} | {flagged} |")
    return head + "\n".join(lines) + "\n"


def write_atomically(path, data, mode="w"):
    tmp = path + ".tmp"
    with open(tmp, mode) as f:
        f.write(data)
    os.replace(tmp, path)


# A 3x5 pixel font for the plot's labels (rows top to bottom, 3 bits each, MSB = left column).
FONT = {
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111", "3": "111001111001111",
    "4": "101101111001001", "5": "111100111001111", "6": "111100111101111", "7": "111001010010010",
    "8": "111101111101111", "9": "111101111001111", "A": "010101111101101", "B": "110101110101110",
    "C": "011100100100011", "D": "110101101101110", "E": "111100110100111", "F": "111100110100100",
    "G": "011100101101011", "H": "101101111101101", "I": "111010010010111", "J": "001001001101010",
    "K": "101101110101101", "L": "100100100100111", "M": "101111111101101", "N": "110101101101101",
    "O": "010101101101010", "P": "110101110100100", "Q": "010101101110011", "R": "110101110101101",
    "S": "011100010001110", "T": "111010010010010", "U": "101101101101111", "V": "101101101101010",
    "W": "101101111111101", "X": "101101010101101", "Y": "101101010010010", "Z": "111001010100111",
    ".": "000000000000010", "_": "000000000000111", "-": "000000111000000", "%": "101001010100101",
    "/": "001001010100100", ":": "000010000010000", "=": "000111000111000", "|": "010010010010010",
    " ": "000000000000000", "(": "010100100100010", ")": "010001001001010", ">": "100010001010100",
    "<": "001010100010001", "+": "000010111010000",
}


class Canvas:
    def __init__(self, width, height):
        self.img = np.full((height, width, 3), 255, np.uint8)

    def rect(self, x0, y0, x1, y1, color):
        h, w = self.img.shape[:2]
        x0, x1 = max(0, int(x0)), min(w, int(x1))
        y0, y1 = max(0, int(y0)), min(h, int(y1))
        if x0 < x1 and y0 < y1:
            self.img[y0:y1, x0:x1] = color

    def text(self, x, y, s, scale=2, color=(0, 0, 0)):
        for c in s.upper():
            glyph = FONT.get(c, FONT[" "])
            for i, bit in enumerate(glyph):
                if bit == "1":
                    gx, gy = x + (i % 3) * scale, y + (i // 3) * scale
                    self.rect(gx, gy, gx + scale, gy + scale, color)
            x += 4 * scale

    def png(self):
        h, w = self.img.shape[:2]
        raw = b"".join(b"\x00" + self.img[y].tobytes() for y in range(h))

        def chunk(kind, data):
            return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def scatter_png(records, panels, fail_translation, fail_rotation_deg):
    """One panel per (pipeline, figure), a pipeline per row: x = figure (linear, its range), y = the step's error score
    max(t_err / (fail_translation * step), r_err / fail_rotation_deg) on a log axis 0.01..100 (1 = the failure
    line). Red = failed step, blue = good; filled = kitti01, hollow = kitti06."""
    cols = 5
    pw, ph, margin = 300, 190, 40
    rows_n = (len(panels) + cols - 1) // cols
    cv = Canvas(cols * (pw + margin) + margin, rows_n * (ph + 2 * margin) + 3 * margin)
    cv.text(margin, 12, "step error score (log, 0.01-100; line = failure) vs figure of merit;"
            " red failed, blue good; filled kitti01, hollow kitti06", 2)
    for n, (pipeline, name) in enumerate(panels):
        group = [r for r in records if r["pipeline"] == pipeline and name in r["fom"]]
        ox = margin + (n % cols) * (pw + margin)
        oy = 2 * margin + (n // cols) * (ph + 2 * margin)
        cv.text(ox, oy - 26, pipeline.replace("FromStereo", ""), 2)
        cv.text(ox, oy - 13, name, 2, (80, 80, 80))
        cv.rect(ox, oy, ox + pw, oy + 1, (0, 0, 0))
        cv.rect(ox, oy + ph, ox + pw, oy + ph + 1, (0, 0, 0))
        cv.rect(ox, oy, ox + 1, oy + ph, (0, 0, 0))
        cv.rect(ox + pw, oy, ox + pw + 1, oy + ph + 1, (0, 0, 0))
        if not group:
            continue
        x = np.array([r["fom"][name] for r in group])
        lo, hi = float(x.min()), float(x.max())
        span = hi - lo if hi > lo else 1.0
        for decade in (-1, 0, 1):  # log grid at 0.1, 1 (the failure line, drawn darker), 10
            gy = oy + ph * (1 - (decade + 2) / 4.0)
            cv.rect(ox + 1, gy, ox + pw, gy + 1, (120, 120, 120) if decade == 0 else (220, 220, 220))
        cv.text(ox, oy + ph + 5, f"{lo:.3g}", 2)
        label = f"{hi:.3g}"
        cv.text(ox + pw - 8 * len(label), oy + ph + 5, label, 2)
        for r, xv in zip(group, x):
            s = max(r["t_rel"] / fail_translation, r["r_err"] / fail_rotation_deg)
            ly = min(2.0, max(-2.0, np.log10(max(s, 1e-9))))
            px = ox + 4 + (pw - 8) * (xv - lo) / span
            py = oy + ph * (1 - (ly + 2) / 4.0)
            color = (220, 30, 30) if r["failed"] else (30, 80, 220)
            cv.rect(px - 3, py - 3, px + 4, py + 4, color)
            if r["clip"] == "kitti06":
                cv.rect(px - 1, py - 1, px + 2, py + 2, (255, 255, 255))
    return cv.png()


# The figures the brief names, per pipeline (the plot's panels and the short table).
HEADLINE = {
    "SdfTrackingFromStereo": ["registration.used_fraction", "registration.mean_abs_sdf_m", "registration.iterations"],
    "DenseRegistrationFromStereo": ["registration.used_fraction", "registration.mean_plane_distance_m",
                                    "registration.iterations"],
    "RegistrationFromStereo": ["registration.ransac_inlier_fraction", "registration.used_fraction",
                               "registration.mean_plane_distance_m"],
    "SparseRegistrationFromStereo": ["registration.used_fraction", "registration.mean_plane_distance_m",
                                     "registration.iterations"],
    "ReconstructionFromStereo": ["registration.used_fraction", "registration.reprojection_rmse_px",
                                 "registration.fundamental_inliers"],
    "EstimationFromStereo": ["registration.used_fraction", "registration.reprojection_rmse_px", "window.cost"],
    "AdjustmentFromStereo": ["registration.used_fraction", "registration.reprojection_rmse_px", "window.cost"],
}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--voxfuse", help="the voxfuse CLI, to run pipelines whose outputs are missing in --runs")
    p.add_argument("--data", default=os.environ.get("VOXFUSE_DATA_DIR", "/work/shared/data"),
                   help="folder with stereo_vo_kitti01 and stereo_vo_kitti06 (default $VOXFUSE_DATA_DIR)")
    p.add_argument("--runs", required=True, help="pipeline outputs: RUNS/CLIP/PIPELINE/{poses.txt,fom.jsonl}")
    p.add_argument("--out", required=True, help="folder for fom_vs_error.md, fom_vs_error.csv, fom_vs_error.png")
    p.add_argument("--rerun", action="store_true", help="run every pipeline again even if its outputs exist")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--disparity-offset", default="auto", help="passed to voxfuse stereo (README's drift table)")
    p.add_argument("--fail-translation", type=float, default=0.10,
                   help="a step failed when its translation error exceeds this share of the true step")
    p.add_argument("--fail-rotation-deg", type=float, default=0.5,
                   help="... or its rotation error exceeds this [deg]")
    args = p.parse_args()
    if args.fail_translation <= 0 or args.fail_rotation_deg <= 0:
        sys.exit("--fail-translation and --fail-rotation-deg must be positive")
    os.makedirs(args.out, exist_ok=True)

    records = load(args)
    jump_names = sorted({n for names in HEADLINE.values() for n in names} | {"disparity.matched_fraction",
                                                                             "fusion.pixels"})
    add_jumps(records, jump_names)
    rows = []
    for pipeline in PIPELINES:
        group = [r for r in records if r["pipeline"] == pipeline]
        late = ("jump.", "motion.")  # figures that need earlier frames: scored on frames k >= 2
        rows += [row for row in analyse(records, pipeline, group) if not row["fom"].startswith(late)]
        rows += [row for row in analyse(records, pipeline, [r for r in group if r["frame"] >= 2])
                 if row["fom"].startswith(late)]
    # Figures every pipeline reports, pooled over all pipelines (does one threshold work for any tracker?).
    rows += [row for row in analyse(records, "all", records) if not row["fom"].startswith(("jump.", "motion."))]
    rows += [row for row in analyse(records, "all", [r for r in records if r["frame"] >= 2])
             if row["fom"].startswith("motion.")]

    lines = ["| clip | pipeline | failed steps | of | max t err [% step] | max rot err [deg] |",
             "|---|---|---:|---:|---:|---:|"]
    for clip in CLIPS:
        for pipeline in PIPELINES:
            g = [r for r in records if r["clip"] == clip and r["pipeline"] == pipeline]
            failed = [r["frame"] for r in g if r["failed"]]
            lines.append(f"| {clip} | {pipeline} | {len(failed)} (frames {','.join(map(str, failed)) or '-'}) | "
                         f"{len(g)} | {100 * max(r['t_rel'] for r in g):.0f} | {max(r['r_err'] for r in g):.2f} |")
    failures = "\n".join(lines) + "\n"
    pooled = ("disparity.matched_fraction", "disparity.mean_confidence", "registration.used_fraction",
              "fusion.pixels", "registration.seconds")
    short = [r for r in rows if r["fom"].replace("jump.", "") in HEADLINE.get(r["group"], []) or
             r["fom"].startswith("motion.") or
             (r["group"] == "all" and r["fom"] in pooled)]
    report = (f"Failed step: translation error > {100 * args.fail_translation:g} % of the true step or rotation "
              f"error > {args.fail_rotation_deg:g} deg.\n\n" + failures + "\nHeadline figures:\n\n" + table(short) +
              "\nEvery figure:\n\n" + table(rows))
    print(report)
    write_atomically(os.path.join(args.out, "fom_vs_error.md"), report)

    names = sorted(set().union(*[r["fom"] for r in records]))
    tmp = os.path.join(args.out, "fom_vs_error.csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["clip", "pipeline", "frame", "t_err_m", "t_err_rel", "r_err_deg", "failed"] + names)
        for r in records:
            w.writerow([r["clip"], r["pipeline"], r["frame"], f"{r['t_err']:.6g}", f"{r['t_rel']:.6g}",
                        f"{r['r_err']:.6g}", int(r["failed"])] + [f"{r['fom'][n]:.6g}" if n in r["fom"] else ""
                                                                   for n in names])
    os.replace(tmp, os.path.join(args.out, "fom_vs_error.csv"))
    panels = [(pl, name) for pl in PIPELINES
              for name in ["disparity.matched_fraction"] + HEADLINE[pl] + ["motion.prediction_miss_m"]]
    write_atomically(os.path.join(args.out, "fom_vs_error.png"),
                     scatter_png(records, panels, args.fail_translation, args.fail_rotation_deg), "wb")
    print(f"wrote {args.out}/fom_vs_error.md, .csv, .png", file=sys.stderr)


if __name__ == "__main__":
    main()
