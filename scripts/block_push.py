#!/usr/bin/env python3
"""What moved block_1 in an episode: the fingers, or block_2 (a `kcacc sim --trace` file).

Sums block_1's path in the floor plane over the episode's steps and splits it by what
touched block_1 in that step, or in the step before (a pushed block slides on): a finger's
lower link or tip (`tip_forces`), block_2 (`block_contact`), both, or nothing (above
--touch N in all; the middle links have no force sensor). With --steps it also lists every
step in which block_1 moved more than 1 mm: the forces on it, block_2's height, tilt and
distance from it.

    kcacc sim curricula/stack_way.kcac --task stack_way_r \\
      --policy RUN/seed_0/checkpoints/stage_2_stack_way_r --trace t.jsonl
    scripts/block_push.py t.jsonl [--steps] [--touch 0.01]
"""
import argparse
import json
import math
import sys


def tilt_degrees(q):
    """The angle between a block's up axis and the world's, from its quaternion (x, y, z, w)."""
    x, y, _, _ = q
    cos = 1.0 - 2.0 * (x * x + y * y)
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def norm(v):
    return math.sqrt(sum(c * c for c in v))


def forces_on_block_1(record):
    """(the three fingers' total contact force on block_1, block_2's on it), N."""
    if "tip_forces" not in record or "block_contact" not in record:
        sys.exit("this trace has no contact forces: write it again with this kcacc's `sim --trace`")
    return sum(norm(finger[0]) for finger in record["tip_forces"]), norm(record["block_contact"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trace")
    ap.add_argument("--touch", type=float, default=0.01, help="finger force that counts as a touch, N")
    ap.add_argument("--steps", action="store_true", help="list the steps in which block_1 moved")
    args = ap.parse_args()

    with open(args.trace) as f:
        records = [json.loads(line) for line in f if line.strip()]
    if not records:
        sys.exit(f"{args.trace}: no steps")
    travelled = {"finger": 0.0, "block_2": 0.0, "both": 0.0, "nothing": 0.0}
    prev = records[0]["block_1"]
    before = (False, False)
    for r in records:
        b1, b2 = r["block_1"], r["block_2"]
        moved = math.hypot(b1[0] - prev[0], b1[1] - prev[1])
        prev = b1
        finger, block = forces_on_block_1(r)
        now = (finger > args.touch, block > args.touch)
        by_finger, by_block = now[0] or before[0], now[1] or before[1]
        before = now
        cause = "both" if by_finger and by_block else "finger" if by_finger else "block_2" if by_block else "nothing"
        travelled[cause] += moved
        if args.steps and moved > 0.001:
            gap = math.hypot(b2[0] - b1[0], b2[1] - b1[1])
            print(
                f"step {r['step']:4}: block_1 moved {moved * 1000:4.1f} mm; force on it: fingers "
                f"{finger:5.2f} N, block_2 {block:5.2f} N; block_2 at z {b2[2]:.3f} m, "
                f"{gap * 100:4.1f} cm from block_1 in x-y, tilted {tilt_degrees(r['block_2_orientation']):3.0f} deg"
            )
    total = sum(travelled.values())
    start, end = records[0]["block_1"], records[-1]["block_1"]
    share = lambda k: f"{travelled[k] * 1000:.1f} mm ({travelled[k] / total * 100 if total else 0:.0f} %)"
    print(
        f"block_1 travelled {total * 1000:.1f} mm in x-y, ending "
        f"{math.hypot(end[0] - start[0], end[1] - start[1]) * 1000:.1f} mm from where it was after step 1: "
        f"pushed by block_2 {share('block_2')}, by a finger {share('finger')}, by both {share('both')}, "
        f"by neither {share('nothing')}"
    )


if __name__ == "__main__":
    main()
