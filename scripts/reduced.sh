#!/usr/bin/env bash
# The reduced-scale reproduction of docs/results.md, every experiment in turn, resumable:
# an interrupted run continues where it stopped (`kcacc run --resume`), a finished one is
# skipped. Usage: scripts/reduced.sh [GROUP...] with groups ladder, levers, lift_levers, shaped, a, b, c, d, b5,
# paper_bc (default: ladder a b c d b5). The levers are what chose the profile; b5 adds
# seeds 3 and 4 to B/C's arms after b; paper_bc is the paper-shaped B and C, beyond this
# budget. Runs go to runs/reduced/<curriculum>. JOBS seeds train at once (default 3).
set -euo pipefail
cd "$(dirname "$0")/.."
KCACC=${KCACC:-target/release/kcacc}
OUT=${OUT:-runs/reduced}
JOBS=${JOBS:-3}
mkdir -p "$OUT"

arm() { # FILE CURRICULUM
    "$KCACC" run "curricula/$1" -c "$2" --out "$OUT/$2" --jobs "$JOBS" --resume -q
}

# Seeds 3 and 4 of an arm, each in a directory of its own (`kcacc report --merge-seeds`
# pools them with the arm's seeds 0-2).
more_seeds() { # CURRICULUM
    local pids=()
    for seed in 3 4; do
        "$KCACC" run curricula/reduced.kcac -c "$1" --seed "$seed" --out "$OUT/$1_seed$seed" --resume -q &
        pids+=($!)
    done
    for p in "${pids[@]}"; do wait "$p"; done
}

main() {
    local groups=("$@")
    [ ${#groups[@]} -eq 0 ] && groups=(ladder a b c d b5)
    for g in "${groups[@]}"; do
        case "$g" in
        ladder)
            for t in reach grasp lift pick stack; do arm reduced.kcac "ladder_$t"; done ;;
        levers)
            arm lever_fast_tips.kcac lever_reach_fast_tips
            arm lever_fast_tips.kcac lever_grasp_fast_tips
            arm lever_joint_positions.kcac lever_reach_joint_positions
            arm lever_joint_deltas.kcac lever_reach_joint_deltas
            arm lever_tip_positions.kcac lever_reach_tip_positions
            arm lever_83hz.kcac lever_reach_83hz
            arm lever_half_updates.kcac lever_reach_half_updates
            arm lever_slow_tips.kcac lever_reach_slow_tips
            arm lever_slow_tips.kcac lever_grasp_slow_tips
            arm lever_slow_tips.kcac lever_reach_nstep
            arm lever_slow_tips.kcac lever_grasp_nstep ;;
        a)
            arm reduced.kcac ladder_stack
            arm reduced.kcac a_stack_eq1 ;;
        b | c)
            arm reduced.kcac ladder_grasp
            arm reduced.kcac b_reach_grasp_short
            arm reduced.kcac bc_reach_grasp_rules ;;
        b5)
            for c in ladder_grasp b_reach_grasp_short bc_reach_grasp_rules; do more_seeds "$c"; done ;;
        d)
            arm reduced.kcac ladder_lift
            arm reduced.kcac d_grasp_lift
            arm reduced.kcac d_grasp_lift_rules ;;
        lift_levers)
            for c in lift_starts lift_demos lift_demos_ln lift_held_demos pick_demos lift_held_demos_bc pick_demos_bc pick_demos_bc10 pick_jitter_demos_bc \
                lift_base lift_held lift_demos_starts lift_gated; do
                arm lift_levers.kcac "$c"
            done ;;
        shaped)
            for c in lift_shaped lift_shaped_demos_bc lift_shaped_starts lift_height lift_ramp lift_height_long ladder_lift_height ladder_lift_height_long pick_rise_long stack_place_long; do arm shaped.kcac "$c"; done
            for c in pick_place_long lift_pick; do arm pick_place.kcac "$c"; done
            arm pick_wide.kcac pick_wide_long
            arm ladder_pick.kcac ladder_lift_pick
            arm stack_chain.kcac lift_pick_stack ;;
        paper_bc)
            # The paper-shaped B and C: not learnable at this budget (docs/results.md).
            arm reduced.kcac ladder_pick
            "$KCACC" sweep curricula/reduced.kcac b_grid --local --jobs "$JOBS" --out "$OUT/b_grid"
            arm reduced.kcac ladder_stack
            arm reduced.kcac c_pick_stack
            arm reduced.kcac c_grasp_pick_stack
            arm reduced.kcac c_rules ;;
        *) echo "unknown group $g (ladder, levers, lift_levers, shaped, a, b, c, d, b5, paper_bc)" >&2; exit 2 ;;
        esac
    done
}

# The whole script is read before anything runs (editing it mid-run cannot change a run).
main "$@"; exit
