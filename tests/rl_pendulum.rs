//! `rl::pendulum::Pendulum` follows gymnasium's Pendulum-v1 step for step.

use kcac::env::{Env, EnvError};
use kcac::rl::pendulum::{Pendulum, MAX_EPISODE_STEPS};

#[test]
fn one_step_matches_the_gymnasium_equations() {
    let mut env = Pendulum::new();
    env.set_state(1.0, 0.5);
    let mut obs = [0f32; 3];
    // action 0.5 → torque 1.0
    let st = env.step(&[0.5], &mut obs).unwrap();
    // costs = th² + 0.1·thdot² + 0.001·u²  (th already in [-π, π])
    let cost = 1.0 + 0.1 * 0.25 + 0.001 * 1.0;
    assert!((st.reward + cost).abs() < 1e-12, "{}", st.reward);
    // newthdot = thdot + (3g/(2l)·sin th + 3/(m l²)·u)·dt
    let thdot = 0.5 + (15.0 * 1.0f64.sin() + 3.0 * 1.0) * 0.05;
    let th = 1.0 + thdot * 0.05;
    let (t, td) = env.state();
    assert!((t - th).abs() < 1e-12 && (td - thdot).abs() < 1e-12);
    assert_eq!(obs, [th.cos() as f32, th.sin() as f32, thdot as f32]);
    assert!(!st.terminated && !st.truncated);
}

#[test]
fn limits_angle_wrap_and_clipping() {
    let mut env = Pendulum::new();
    let mut obs = [0f32; 3];
    // the angle cost uses the angle wrapped to [-π, π): 2π + 0.1 costs like 0.1
    env.set_state(2.0 * std::f64::consts::PI + 0.1, 0.0);
    let st = env.step(&[0.0], &mut obs).unwrap();
    assert!((st.reward + 0.01).abs() < 1e-9, "{}", st.reward);
    // speed is clipped to ±8, torque to ±2 (action beyond ±1 does not add torque)
    env.set_state(0.0, 7.99);
    env.step(&[1.0], &mut obs).unwrap();
    assert_eq!(env.state().1, 8.0);
    let mut a = Pendulum::new();
    let mut b = Pendulum::new();
    a.set_state(0.3, 0.0);
    b.set_state(0.3, 0.0);
    let ra = a.step(&[1.0], &mut obs).unwrap();
    let rb = b.step(&[1.0], &mut obs).unwrap();
    assert_eq!(ra, rb);
}

#[test]
fn episodes_truncate_after_200_steps() {
    let mut env = Pendulum::new();
    let mut obs = [0f32; 3];
    env.reset(3, &mut obs).unwrap();
    for i in 1..=MAX_EPISODE_STEPS {
        let st = env.step(&[0.1], &mut obs).unwrap();
        assert_eq!(st.truncated, i == MAX_EPISODE_STEPS);
        assert!(!st.terminated);
    }
    assert_eq!(env.step(&[0.0], &mut obs), Err(EnvError::NotRunning));
}

#[test]
fn reset_draws_the_gymnasium_start_distribution_from_the_seed() {
    let mut env = Pendulum::new();
    let mut obs = [0f32; 3];
    let mut seen = Vec::new();
    for seed in 0..200 {
        env.reset(seed, &mut obs).unwrap();
        let (th, thdot) = env.state();
        assert!((-std::f64::consts::PI..=std::f64::consts::PI).contains(&th));
        assert!((-1.0..=1.0).contains(&thdot));
        assert!(
            ((obs[0] as f64) - th.cos()).abs() < 1e-6 && ((obs[1] as f64) - th.sin()).abs() < 1e-6
        );
        seen.push(th);
    }
    assert!(seen.iter().any(|&t| t > 2.5) && seen.iter().any(|&t| t < -2.5));
    let mut again = [0f32; 3];
    env.reset(17, &mut obs).unwrap();
    env.reset(17, &mut again).unwrap();
    assert_eq!(obs, again);
}

#[test]
fn bad_actions_are_errors() {
    let mut env = Pendulum::new();
    let mut obs = [0f32; 3];
    env.reset(0, &mut obs).unwrap();
    assert_eq!(
        env.step(&[0.0, 1.0], &mut obs),
        Err(EnvError::ActionLength {
            expected: 1,
            got: 2
        })
    );
    assert_eq!(
        env.step(&[f32::NAN], &mut obs),
        Err(EnvError::NonFiniteAction { index: 0 })
    );
    assert!(env.reset(0, &mut [0f32; 2]).is_err());
}
