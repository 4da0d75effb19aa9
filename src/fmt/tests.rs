use super::format_text;
use std::path::Path;

fn fmt(s: &str) -> String {
    match format_text(Path::new("t.kcac"), s) {
        Ok(out) => {
            let again = format_text(Path::new("t.kcac"), &out).expect("formats again");
            assert_eq!(again, out, "not idempotent");
            out
        }
        Err(d) => panic!("{:?}", d.iter().map(|d| d.to_string()).collect::<Vec<_>>()),
    }
}

#[test]
fn spacing_is_canonical() {
    assert_eq!(
        fmt("component  a=clamp( 1-(dist( tips ,block_2 )-0.02)/0.3 ,0,1 )\n"),
        "component a = clamp(1 - (dist(tips, block_2) - 0.02) / 0.3, 0, 1)\n"
    );
    assert_eq!(
        fmt("component v = - norm(delta(joint_vel))\ncomponent z = block_2 . z-[0,0 ,1].z\n"),
        "component v = -norm(delta(joint_vel))\ncomponent z = block_2.z - [0, 0, 1].z\n"
    );
    assert_eq!(
        fmt("component c = not( a<1 )and b>=2 or-a == 1\n"),
        "component c = not (a < 1) and b >= 2 or -a == 1\n"
    );
}

#[test]
fn signs_in_rewards_and_params() {
    assert_eq!(
        fmt("task t { reward = - 750 end-250 move+0.5*goal1\n}\n"),
        "task t { reward = -750 end - 250 move + 0.5 * goal1\n}\n"
    );
    assert_eq!(
        fmt("params p {\n\tgamma -0.5 , hidden[ 256,256 ],lr 1e-4\n}"),
        "params p {\n  gamma -0.5, hidden [256, 256], lr 1e-4\n}\n"
    );
}

#[test]
fn indentation_follows_brackets_and_continuations() {
    let src = "task t {\nreward = when a > 1 { 1 x }\nelse { 2 y\n- when b { 3 z } }\n+ 1 w\n      success = goal2\n}\n";
    assert_eq!(
        fmt(src),
        "task t {\n  reward = when a > 1 { 1 x }\n    else { 2 y\n      - when b { 3 z } }\n    + 1 w\n  success = goal2\n}\n"
    );
    assert_eq!(
        fmt("component a = dist(\ntips,\n   block_2)\ncomponent b = 1 +\n2\n"),
        "component a = dist(\n  tips,\n  block_2)\ncomponent b = 1 +\n  2\n"
    );
}

#[test]
fn blank_lines_are_collapsed_and_trimmed_inside_blocks() {
    assert_eq!(
        fmt("\n\n// head\n\n\n\ncurriculum c {\n\n  stage a for 1 episodes\n\n\n  stage b for 2 episodes\n\n}\n\n\n"),
        "// head\n\ncurriculum c {\n  stage a for 1 episodes\n\n  stage b for 2 episodes\n}\n"
    );
    assert_eq!(fmt(""), "");
    assert_eq!(fmt("\n\n  \n"), "");
}

#[test]
fn comments_stay_and_align() {
    let src = "rules r {\n  metric cosine\n  similarity < 0.45 => after 60 episodes, next a // low\n  similarity in 0.45..0.65  =>  after 300 episodes, next a // mid\n  similarity >= 0.65 => after 1200 episodes, next b   // high\n}\n";
    assert_eq!(
        fmt(src),
        "rules r {\n  metric cosine\n  similarity < 0.45         => after 60 episodes,   next a  // low\n  similarity in 0.45..0.65  => after 300 episodes,  next a  // mid\n  similarity >= 0.65        => after 1200 episodes, next b  // high\n}\n"
    );
    let src = "/// doc  \n///   indented\ncomponent a = /* inline */ x  // trailing   \n/* block\n   over lines   \n*/\ntask t { }\n";
    assert_eq!(
        fmt(src),
        "/// doc\n///   indented\ncomponent a = /* inline */ x  // trailing\n/* block\n   over lines\n*/\ntask t {}\n"
    );
}

#[test]
fn every_token_survives_tight_writing() {
    // Written with no optional whitespace at all (where the grammar allows it).
    let src = "rules r{similarity in[0.1,0.2)=>after 3 episodes,next p similarity<0.1=>next p}";
    assert_eq!(
        fmt(src),
        "rules r { similarity in [0.1, 0.2)  => after 3 episodes, next p similarity < 0.1 => next p }\n"
    );
    assert_eq!(
        fmt("curriculum c{seeds[0,1]stage t for 250episodes transfer weights,alpha}"),
        "curriculum c { seeds [0, 1] stage t for 250 episodes transfer weights, alpha }\n"
    );
}

#[test]
fn crlf_and_bom_become_plain_lines() {
    assert_eq!(
        fmt("\u{FEFF}component a = x\r\n\r\ncomponent b = y // c\r\n"),
        "component a = x\n\ncomponent b = y  // c\n"
    );
}

#[test]
fn syntax_errors_are_reported_not_formatted() {
    let e = format_text(Path::new("bad.kcac"), "component a = \n").unwrap_err();
    assert_eq!(e.len(), 1);
    assert!(e[0].to_string().starts_with("bad.kcac:"), "{}", e[0]);
}
