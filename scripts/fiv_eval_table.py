#!/usr/bin/python3
"""The cross-scene tables of docs/evaluation.md from fiv_score_pipeline's summaries.

  scripts/fiv_eval_table.py [--compact] OUT_ROOT SCENE[:NAME,NAME...] ... > tables.md

OUT_ROOT/<scene>/summary.txt (scripts/fiv_eval_pipeline.sh) per scene; the optional names label
the scene's true objects in the scorer's order (object0, object1, ...). Writes the masks per
scene and camera, the shapes per object, velocities / liquid / composite per scene and the
issue-15 targets per scene (met or not, with the figure). A missing summary is a row saying so.
--compact: one table, a row per figure and a column per scene (the README's).
"""
import math
import os
import sys


def read_summary(path):
    s = {}
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 2:
                s[" ".join(parts[:-1])] = parts[-1]
    return s


def num(s, key):
    try:
        return float(s[key])
    except (KeyError, ValueError):
        return math.nan


def object_count(s):
    n = num(s, "objects")
    return 0 if math.isnan(n) else int(n)


def pct(v, digits=1, sign=False):
    if math.isnan(v):
        return "n/a"
    return ("%+.*f" if sign else "%.*f") % (digits, v)


def compact_table(scenes):
    """A row per figure, a column per scene; an object's label before its figures where there are several."""
    done = [(n, l, s) for n, l, s in scenes if s is not None]

    def per_object(s, labels, fmt):
        n = object_count(s)
        parts = [fmt("object%d_" % o) for o in range(n)]
        if n == 1:
            return parts[0]
        return ", ".join("%s %s" % (labels[o] if o < len(labels) else "object %d" % o, parts[o]) for o in range(n))

    rows = [
        ("mask IoU min over frames, left / right",
         lambda s, l: "%.3f / %.3f" % (num(s, "left_iou_min"), num(s, "right_iou_min"))),
        ("mask boundary F min, left / right",
         lambda s, l: "%.3f / %.3f" % (num(s, "left_bf_min"), num(s, "right_bf_min"))),
        ("true cast shadow masked as foreground, left / right",
         lambda s, l: "no shadow" if not num(s, "left_shadow_pixels") > 0 else "%.0f / %.0f %%" % (
             num(s, "left_shadow_as_foreground_percent"), num(s, "right_shadow_as_foreground_percent"))),
        ("disparity inside the true mask: bad-1.0 of the covered, coverage",
         lambda s, l: "%.2f %%, %.1f %%" % (num(s, "disparity_bad_percent"), num(s, "disparity_coverage_percent"))),
        ("object volume error, median / worst frame",
         lambda s, l: per_object(s, l, lambda k: "%s / %s %%" % (pct(num(s, k + "volume_error_median_percent"), sign=True),
                                                                 pct(num(s, k + "volume_error_worst_percent"), sign=True)))),
        ("p95 distance mesh→truth, median / worst frame",
         lambda s, l: per_object(s, l, lambda k: "%s / %s %%" % (pct(num(s, k + "p95_mesh_to_truth_median_percent")),
                                                                 pct(num(s, k + "p95_mesh_to_truth_worst_percent"))))),
        ("Hausdorff mesh→truth / truth→mesh, worst frame",
         lambda s, l: per_object(s, l, lambda k: "%s / %s m" % (
             pct(num(s, k + "hausdorff_mesh_to_truth_worst_percent") * num(s, k + "size_m") / 100, 2),
             pct(num(s, k + "hausdorff_truth_to_mesh_worst_percent") * num(s, k + "size_m") / 100, 2)))),
        ("completeness (true surface within 5 % of size), median / min",
         lambda s, l: per_object(s, l, lambda k: "%s / %s %%" % (pct(num(s, k + "completeness_median_percent")),
                                                                 pct(num(s, k + "completeness_min_percent"))))),
        ("velocity error median, visible / hidden vertices",
         lambda s, l: "%s / %s %%" % (pct(num(s, "velocity_visible_median_percent")),
                                     pct(num(s, "velocity_hidden_median_percent")))),
        ("liquid inside the true object (of the liquid cells)",
         lambda s, l: "%s %%" % pct(num(s, "liquid_inside_percent"), 2)),
        ("composite changed where the true object occludes the liquid",
         lambda s, l: "%s %% of %.1fk px" % (pct(num(s, "occluded_changed_percent"), 1), num(s, "occluded_pixels") / 1000)),
    ]
    out = ["| figure | " + " | ".join(n for n, _, _ in done) + " |", "|---|" + "---|" * len(done)]
    for title, f in rows:
        out.append("| " + title + " | " + " | ".join(f(s, l) for _, l, s in done) + " |")
    return "\n".join(out)


def main(argv):
    compact = len(argv) > 1 and argv[1] == "--compact"
    if compact:
        argv = argv[1:]
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    root = argv[1]
    scenes = []
    for arg in argv[2:]:
        name, _, labels = arg.partition(":")
        path = os.path.join(root, name, "summary.txt")
        s = read_summary(path) if os.path.isfile(path) else None
        scenes.append((name, [l for l in labels.split(",") if l], s))

    if compact:
        print(compact_table(scenes))
        return 0
    out = []
    w = out.append
    w("| scene | camera | IoU min | IoU median | boundary F min | boundary F median | true cast shadow masked as foreground |")
    w("|---|---|---|---|---|---|---|")
    for name, _, s in scenes:
        if s is None:
            w("| %s | – | no result | | | | |" % name)
            continue
        for cam in ("left", "right"):
            shadow = num(s, cam + "_shadow_pixels")
            sh = "no shadow" if not shadow > 0 else "%.0f %% of %.1fk px" % (
                num(s, cam + "_shadow_as_foreground_percent"), shadow / 1000)
            w("| %s | %s | %.3f | %.3f | %.3f | %.3f | %s |" % (
                name, cam, num(s, cam + "_iou_min"), num(s, cam + "_iou_median"), num(s, cam + "_bf_min"),
                num(s, cam + "_bf_median"), sh))
    w("")
    w("| scene | disparity bad-1.0 (of covered) | coverage | closed meshes |")
    w("|---|---|---|---|")
    for name, _, s in scenes:
        if s is not None:
            w("| %s | %.2f %% | %.1f %% | %s of %s |" % (name, num(s, "disparity_bad_percent"),
                                                     num(s, "disparity_coverage_percent"),
                                                     s.get("watertight_frames", "?"), s.get("frames", "?")))
    w("")
    w("| scene, object (size) | volume error median / worst | p95 mesh→truth median / worst | Hausdorff mesh→truth worst "
      "| p95 truth→mesh median, Hausdorff worst | completeness median / min |")
    w("|---|---|---|---|---|---|")
    for name, labels, s in scenes:
        if s is None:
            continue
        for o in range(object_count(s)):
            k = "object%d_" % o
            size = num(s, k + "size_m")
            label = labels[o] if o < len(labels) else "object %d" % o
            haus = num(s, k + "hausdorff_mesh_to_truth_worst_percent")
            w("| %s: %s (%.2f m) | %s / %s %% | %s / %s %% | %s %% (%s m) | %s %%, %s %% | %s / %s %% |" % (
                name, label, size, pct(num(s, k + "volume_error_median_percent"), sign=True),
                pct(num(s, k + "volume_error_worst_percent"), sign=True), pct(num(s, k + "p95_mesh_to_truth_median_percent")),
                pct(num(s, k + "p95_mesh_to_truth_worst_percent")), pct(haus), pct(haus * size / 100, 2),
                pct(num(s, k + "p95_truth_to_mesh_median_percent")), pct(num(s, k + "hausdorff_truth_to_mesh_worst_percent")),
                pct(num(s, k + "completeness_median_percent")), pct(num(s, k + "completeness_min_percent"))))
        if s.get("object_count_changes", "0") != "0":
            w("| %s: object count changed in %s frames (left out above) | | | | | |" % (name, s["object_count_changes"]))
    w("")
    w("| scene (peak speed) | velocity visible median / p90 / worst frame | hidden median / p90 / worst frame "
      "| liquid inside the true object | composite changed where the object occludes the liquid |")
    w("|---|---|---|---|---|")
    for name, _, s in scenes:
        if s is None:
            continue
        w("| %s (%.2f m/s) | %s / %s / %s %% | %s / %s / %s %% | %s %% of %.0fk cells | %s %% of %.1fk px |" % (
            name, num(s, "peak_speed_mps"), pct(num(s, "velocity_visible_median_percent")),
            pct(num(s, "velocity_visible_p90_percent")), pct(num(s, "velocity_visible_worst_frame_median_percent")),
            pct(num(s, "velocity_hidden_median_percent")), pct(num(s, "velocity_hidden_p90_percent")),
            pct(num(s, "velocity_hidden_worst_frame_median_percent")), pct(num(s, "liquid_inside_percent"), 2),
            num(s, "liquid_cells") / 1000, pct(num(s, "occluded_changed_percent"), 2), num(s, "occluded_pixels") / 1000))
    w("")

    # The targets: every frame for masks, volume and p95 (worst frame), medians for velocities.
    def objects(s):
        return ["object%d_" % o for o in range(object_count(s))]

    def verdict(ok, text):
        return ("met: " if ok else "**not met**: ") + text

    cells = {}
    for name, labels, s in scenes:
        if s is None:
            continue
        lab = lambda o: (labels[o] if o < len(labels) else "object %d" % o)
        iou = min(num(s, "left_iou_min"), num(s, "right_iou_min"))
        c = [verdict(iou >= 0.95, "min %.3f / %.3f" % (num(s, "left_iou_min"), num(s, "right_iou_min")))]
        vol = [(lab(i), num(s, k + "volume_error_worst_percent"), num(s, k + "volume_error_median_percent"))
               for i, k in enumerate(objects(s))]
        c.append(verdict(all(abs(v[1]) <= 15 for v in vol),
                         ", ".join("%s%s / %s %%" % ((v[0] + " ") if len(vol) > 1 else "", pct(v[2], sign=True),
                                                     pct(v[1], sign=True)) for v in vol)))
        p95 = [(lab(i), num(s, k + "p95_mesh_to_truth_worst_percent"), num(s, k + "p95_mesh_to_truth_median_percent"))
               for i, k in enumerate(objects(s))]
        c.append(verdict(all(v[1] <= 5 for v in p95),
                         ", ".join("%s%s / %s %%" % ((v[0] + " ") if len(p95) > 1 else "", pct(v[2]), pct(v[1]))
                                   for v in p95)))
        vv, vh = num(s, "velocity_visible_median_percent"), num(s, "velocity_hidden_median_percent")
        c.append(verdict(vv <= 10, pct(vv, 2) + " %"))  # two decimals: a figure at the bound reads as met or not
        c.append(verdict(vh <= 15, pct(vh, 2) + " %"))
        cells[name] = c
    names = [n for n, _, s in scenes if s is not None]
    targets = ["mask IoU ≥ 0.95, both cameras, every foreground frame (min left / right)",
               "object volume within ±15 %, every frame (median / worst)",
               "p95 mesh→truth ≤ 5 % of the object's size, every frame (median / worst)",
               "median velocity error ≤ 10 % of peak, visible vertices",
               "median velocity error ≤ 15 % of peak, hidden vertices"]
    w("| target | " + " | ".join(names) + " |")
    w("|---|" + "---|" * len(names))
    for i, t in enumerate(targets):
        w("| " + t + " | " + " | ".join(cells[n][i] for n in names) + " |")
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
