#!/usr/bin/python3
"""Makes a small contract bag for the bagtools integration tests with fiv_make_bag.

Left/right PNG folders of a textured fronto-parallel plane that slides right by 2 px per frame,
the right view shifted by the plane's disparity, plus an empty-background folder (the plane
without the moving square), and ROS camera_info YAMLs (zero distortion, fx = 100 px,
baseline 0.1 m). Usage: make_test_bag.py FIV_MAKE_BAG OUTPUT.bag [FRAMES] [BACKGROUND] [COMPRESSION]
"""
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np

W, H, FX, BASELINE, DISPARITY = 96, 72, 100.0, 0.1, 4


def yaml(path, name, right):
    p3 = -FX * BASELINE if right else 0.0
    with open(path, "w") as f:
        f.write(f"""image_width: {W}
image_height: {H}
camera_name: {name}
camera_matrix:
  rows: 3
  cols: 3
  data: [{FX}, 0, {W / 2}, 0, {FX}, {H / 2}, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [{FX}, 0, {W / 2}, {p3}, 0, {FX}, {H / 2}, 0, 0, 0, 1, 0]
""")


def main():
    make_bag, out = sys.argv[1], sys.argv[2]
    frames = int(sys.argv[3]) if len(sys.argv) > 3 else 8
    background = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    compression = sys.argv[5] if len(sys.argv) > 5 else "none"
    rng = np.random.default_rng(7)
    texture = rng.integers(0, 255, size=(H, W + 64 + DISPARITY, 3), dtype=np.uint8)
    with tempfile.TemporaryDirectory() as tmp:
        dirs = {k: os.path.join(tmp, k) for k in ("left", "right", "left_bg", "right_bg")}
        for d in dirs.values():
            os.makedirs(d)
        for i in range(frames + background):
            moving = i >= background
            k = i - background
            left = texture[:, DISPARITY:DISPARITY + W].copy()
            right = texture[:, 0:W].copy()  # the plane appears DISPARITY px further left in the right view
            if moving:
                x = 10 + 2 * k
                left[20:40, x:x + 16] = (255, 40 * (k % 6), 0)
                right[20:40, x - DISPARITY:x - DISPARITY + 16] = (255, 40 * (k % 6), 0)
            sub = ("left", "right") if moving else ("left_bg", "right_bg")
            idx = k if moving else i
            cv2.imwrite(os.path.join(dirs[sub[0]], f"{idx:04d}.png"), left)
            cv2.imwrite(os.path.join(dirs[sub[1]], f"{idx:04d}.png"), right)
        yaml(os.path.join(tmp, "left.yaml"), "left", False)
        yaml(os.path.join(tmp, "right.yaml"), "right", True)
        cmd = [make_bag, "--left", dirs["left"], "--right", dirs["right"], "--left_info",
               os.path.join(tmp, "left.yaml"), "--right_info", os.path.join(tmp, "right.yaml"),
               "--output", out, "--fps", "10", "--image_compression", compression]
        if background:
            cmd += ["--left_background", dirs["left_bg"], "--right_background", dirs["right_bg"]]
        subprocess.run(cmd, check=True)


if __name__ == "__main__":
    main()
