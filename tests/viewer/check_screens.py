"""Checks browser_test.sh's screenshots against what the page says it drew (its status JSON).

- the robot (orange, 0xff7f0e, shaded) is drawn, and at least 90 % of its pixels lie in the robot's
  projected bounding box (robot_box, canvas pixels, 8 px of slack);
- the obstacles (grey-blue, 0x8d99ae, shaded) cover at least 5 % of their projected box;
- the frame at t = 1 differs from the one at t = 0 (the robot moved), and the page says so.
Usage: check_screens.py DIR (with t0.png, t1.png, t0.json, t1.json)
"""
import colorsys
import json
import sys

from PIL import Image


def classes(image, width, height):
    """Pixel coordinates of robot-orange and obstacle-grey-blue pixels inside the canvas."""
    robot, obstacle = [], []
    px = image.load()
    for y in range(min(height, image.height)):
        for x in range(min(width, image.width)):
            r, g, b = px[x, y][:3]
            h, s, v = colorsys.rgb_to_hsv(r / 255, g / 255, b / 255)
            hue = h * 360
            if 15 <= hue <= 40 and s > 0.6 and v > 0.3:
                robot.append((x, y))
            elif 195 <= hue <= 240 and 0.08 < s < 0.45 and 0.2 < v < 0.9:
                obstacle.append((x, y))
    return robot, obstacle


def inside(points, box, slack=0):
    x0, y0, x1, y1 = box
    return sum(1 for x, y in points if x0 - slack <= x <= x1 + slack and y0 - slack <= y <= y1 + slack)


def main(folder):
    failures = []
    shots = {}
    for t in ("0", "1"):
        status = json.load(open(f"{folder}/t{t}.json"))
        image = Image.open(f"{folder}/t{t}.png").convert("RGB")
        if not status.get("ready"):
            failures.append(f"t={t}: the page is not ready: {status}")
            continue
        w, h = status["canvas"]
        robot, obstacle = classes(image, w, h)
        rb, sb = status["robot_box"], status["scene_box"]
        in_robot = inside(robot, rb, 8)
        area = max(1, (sb[2] - sb[0]) * (sb[3] - sb[1]))
        in_scene = inside(obstacle, sb, 2)
        print(f"check_screens: t={t}: robot pixels {len(robot)} ({in_robot} in its box {rb}), "
              f"obstacle pixels {in_scene} in their box {sb} ({100 * in_scene / area:.1f} %)")
        if len(robot) < 300:
            failures.append(f"t={t}: only {len(robot)} robot-coloured pixels: the robot is not drawn")
        elif in_robot < 0.9 * len(robot):
            failures.append(f"t={t}: {len(robot) - in_robot} of {len(robot)} robot pixels outside the robot's box {rb}")
        if in_scene < 0.05 * area:
            failures.append(f"t={t}: obstacles cover {in_scene} pixels of their {area}-pixel box: not drawn")
        shots[t] = (image, status)
    if len(shots) == 2:
        (a, sa), (b, sb_) = shots["0"], shots["1"]
        diff = sum(1 for p, q in zip(a.getdata(), b.getdata()) if max(abs(p[i] - q[i]) for i in range(3)) > 40)
        print(f"check_screens: {diff} pixels differ between t=0 and t=1; frames {sa['frames']} -> {sb_['frames']}")
        if diff < 500:
            failures.append(f"only {diff} pixels differ between t=0 and t=1: scrubbing does not move the robot")
        if sa["frames"] == sb_["frames"] or sa["robot_box"] == sb_["robot_box"]:
            failures.append("the page reports the same frame and robot box at t=0 and t=1")
    for f in failures:
        print("check_screens: " + f, file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
