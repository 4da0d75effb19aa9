#!/usr/bin/env python3
"""The log-rank test of two arms' times, as `kcacc report` computes it (src/report/survival.rs:
hypergeometric variance for ties, the exact permutation p-value over seed labellings), for
arms whose run directories are no longer at hand but whose per-seed times are recorded
(docs/results.md). A time is a number (the event: the first solved evaluation) or `>N`
(censored: never solved in the N steps the seed ran).

    scripts/logrank.py --a 192000 196500 231000 234000 '>300000' --b '>300000' ...

Checked against the report's own figure for section 3d's tuning seeds (`lift_pick` against
`pick_place_long`: p 0.40): scripts/logrank.py --a 169500 249000 '>300000' --b '>300000'
'>300000' '>300000'.
"""
import argparse
import itertools


def parse(values):
    out = []
    for v in values:
        if v.startswith(">"):
            out.append((float(v[1:]), False))
        else:
            out.append((float(v), True))
    return out


def statistic(sorted_obs, in_a):
    """(O, E, V) of the seeds flagged in `in_a` (over the time-sorted pooled seeds)."""
    o = e = v = 0.0
    i = 0
    n_all = len(sorted_obs)
    while i < n_all:
        t = sorted_obs[i][0]
        j = i
        while j < n_all and sorted_obs[j][0] == t:
            j += 1
        events = [k for k in range(i, j) if sorted_obs[k][1]]
        if events:
            risk = range(i, n_all)
            n = len(risk)
            d = len(events)
            n_a = sum(1 for k in risk if in_a[k])
            o += sum(1 for k in events if in_a[k])
            e += d * n_a / n
            if n > 1:
                v += d * (n_a / n) * (1 - n_a / n) * (n - d) / (n - 1)
        i = j
    return o, e, v


def chi2(sorted_obs, in_a):
    o, e, v = statistic(sorted_obs, in_a)
    if v > 0:
        return (o - e) ** 2 / v
    return 0.0 if abs(o - e) < 1e-12 else float("inf")


def log_rank(a, b):
    pooled = sorted([(t, ev, True) for t, ev in a] + [(t, ev, False) for t, ev in b],
                    key=lambda x: x[0])
    obs = [(t, ev) for t, ev, _ in pooled]
    in_a = [arm for _, _, arm in pooled]
    o, e, v = statistic(obs, in_a)
    if not any(ev for _, ev in obs) or v <= 0:
        return None
    x = (o - e) ** 2 / v
    tol = 1e-9 * max(x, 1.0)
    n = len(obs)
    extreme = total = 0
    best, at_best = float("-inf"), 0
    for chosen in itertools.combinations(range(n), len(a)):
        mask = [False] * n
        for k in chosen:
            mask[k] = True
        y = chi2(obs, mask)
        total += 1
        if y >= x - tol:
            extreme += 1
        same = 1e-9 * max(abs(y), 1.0)
        if y > best + same:
            best, at_best = y, 1
        elif abs(y - best) <= same:
            at_best += 1
    return {"chi2": x, "p": extreme / total, "min_p": at_best / total, "observed": o,
            "expected": e, "events": sum(1 for _, ev in obs if ev), "labellings": total}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", nargs="+", required=True, help="arm a's times (>N: censored)")
    ap.add_argument("--b", nargs="+", required=True, help="arm b's times (>N: censored)")
    args = ap.parse_args()
    r = log_rank(parse(args.a), parse(args.b))
    if r is None:
        print("no event in either arm: nothing to compare")
        return
    side = "a sooner" if r["observed"] > r["expected"] else "b sooner"
    print(f"log-rank: chi2 {r['chi2']:.2f}, exact p {r['p']:.3f} over {r['labellings']} "
          f"labellings (smallest possible {r['min_p']:.3f}), {r['events']} events, "
          f"O {r['observed']:.2f} vs E {r['expected']:.2f} ({side})")


if __name__ == "__main__":
    main()
