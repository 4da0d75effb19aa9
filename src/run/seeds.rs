//! Environment reset seeds, derived from the run seed so that every episode's set-up is
//! reproducible on its own (a resumed run resets exactly as an uninterrupted one).

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The reset seed of training episode `episode` (1-based, counted over all stages).
pub fn episode_seed(run_seed: u64, episode: u64) -> u64 {
    splitmix64(splitmix64(run_seed ^ 0x7261_696E) ^ episode)
}

/// The reset seed of demonstration episode `index` (0-based) of stage `stage` (0-based).
pub fn demo_seed(run_seed: u64, stage: usize, index: u32) -> u64 {
    splitmix64(splitmix64(splitmix64(run_seed ^ 0x6465_6D6F) ^ stage as u64) ^ index as u64)
}

/// Whether training episode `episode` begins along a scripted episode (with probability
/// `share`) and, if so, after how many of the script's steps (1..steps): a pure function
/// of the run seed and the episode, so a resumed run starts its episodes exactly as an
/// uninterrupted one.
pub fn scripted_start(run_seed: u64, episode: u64, share: f64, steps: u32) -> Option<u32> {
    if share <= 0.0 || steps < 2 {
        return None;
    }
    let h = splitmix64(splitmix64(run_seed ^ 0x7374_6172) ^ episode);
    // 53 bits → a uniform fraction in [0, 1).
    let u = (h >> 11) as f64 / (1u64 << 53) as f64;
    if u >= share {
        return None;
    }
    let k = splitmix64(h) % u64::from(steps - 1);
    Some(k as u32 + 1)
}

/// The reset seed of evaluation episode `index` (0-based). The same set-ups are used at every
/// evaluation so that successive evaluations are comparable.
pub fn eval_seed(run_seed: u64, index: u32) -> u64 {
    splitmix64(splitmix64(run_seed ^ 0x6576_616C) ^ index as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_across_episodes_runs_and_purposes() {
        let mut all = std::collections::HashSet::new();
        for run in 0..4 {
            for e in 1..50 {
                assert!(all.insert(episode_seed(run, e)));
            }
            for i in 0..10 {
                assert!(all.insert(eval_seed(run, i)));
            }
        }
        assert_eq!(episode_seed(3, 7), episode_seed(3, 7));
    }
}
