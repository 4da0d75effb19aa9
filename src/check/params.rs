//! `params` sets and the `scene` block: each key, the kind of its value, its range and its
//! default come from the one key table (`vocab::keys`); this file reads a written value
//! against its key's row and puts it into the model.

use super::checker::{did_you_mean, Checker};
use super::diagnostic::Label;
use super::model::{self, ActionMode, EntCoef, Script, TargetEntropy};
use crate::num::Num;
use crate::syntax::ast::{self, ParamValue};
use crate::syntax::Span;
use crate::vocab::keys::{self, Kind, Param, SceneKey, Spec, PARAMS, SCENE};

/// A written value of the kind its key takes, in range.
enum Value {
    Num(Num),
    Whole(u64),
    Bool(bool),
    Word(String),
    Widths(Vec<u32>),
    /// `auto`, or `auto x`.
    Auto(Option<Num>),
}

impl Value {
    fn num(self) -> Option<Num> {
        match self {
            Value::Num(n) => Some(n),
            _ => None,
        }
    }

    fn whole(self) -> Option<u64> {
        match self {
            Value::Whole(n) => Some(n),
            _ => None,
        }
    }

    /// A whole number for a `u32` field (the table's ranges keep every one in `u32`).
    fn count(self) -> Option<u32> {
        self.whole().and_then(|n| u32::try_from(n).ok())
    }
}

/// The words of the key table that say where a key's value is wrong.
struct Block {
    unknown_code: &'static str,
    duplicate_code: &'static str,
    /// `parameter`, `scene setting`.
    noun: &'static str,
    /// `a parameter`, `a setting` (the unknown key's label).
    label: &'static str,
    /// How the help lists the keys (`the keys are a, b, c`).
    list: String,
    keys: Vec<&'static str>,
}

impl Block {
    fn params() -> Block {
        let keys = keys::keys(&PARAMS);
        Block {
            unknown_code: "kcac::params::unknown_key",
            duplicate_code: "kcac::params::duplicate_key",
            noun: "parameter",
            label: "not a parameter",
            list: format!("keys are {}", keys.join(", ")),
            keys,
        }
    }

    fn scene() -> Block {
        let keys = keys::keys(&SCENE);
        Block {
            unknown_code: "kcac::scene::unknown_key",
            duplicate_code: "kcac::scene::duplicate_key",
            noun: "scene setting",
            label: "not a setting",
            list: format!("settings are {}", keys::and_list(&keys)),
            keys,
        }
    }
}

impl Checker<'_> {
    fn value_kind(&mut self, file: usize, key: &str, v: &ParamValue, want: &str) {
        let found = match v {
            ParamValue::Number(_) => "a number",
            ParamValue::Auto { .. } => "`auto`",
            ParamValue::List { .. } => "a list",
            ParamValue::Word(_) => "a word",
        };
        self.error(
            "kcac::params::value",
            file,
            v.span(),
            format!("`{key}` takes {want}, found {found}"),
            format!("{found} here"),
        );
    }

    /// The spec of the key written at `key_span`, or an unknown-key error; `None` also for
    /// a key already set (a duplicate-key error).
    fn known_key<K: Copy>(
        &mut self,
        block: &Block,
        table: &'static [Spec<K>],
        file: usize,
        key: &str,
        key_span: Span,
        seen: &mut Vec<(&'static str, Span)>,
    ) -> Option<&'static Spec<K>> {
        let Some(spec) = keys::find(table, key) else {
            let help = match did_you_mean(key, &block.keys) {
                Some(s) => format!("did you mean `{s}`? The {}", block.list),
                None => format!("the {}", block.list),
            };
            self.error(
                block.unknown_code,
                file,
                key_span,
                format!("unknown {} `{key}`", block.noun),
                block.label,
            )
            .help = Some(help);
            return None;
        };
        if let Some((_, first)) = seen.iter().find(|(k, _)| *k == spec.key) {
            let first = *first;
            self.error(
                block.duplicate_code,
                file,
                key_span,
                format!("`{key}` is set twice"),
                "set again here",
            )
            .secondary
            .push(Label {
                span: first,
                text: "first set here".into(),
            });
            return None;
        }
        seen.push((spec.key, key_span));
        Some(spec)
    }

    /// `v` read as the key's kind and checked against its range, or an error at it.
    /// `word_code`: the code for a word that is not one of the key's words.
    fn value(
        &mut self,
        file: usize,
        key: &str,
        kind: Kind,
        v: &ParamValue,
        word_code: &'static str,
    ) -> Option<Value> {
        let range_err = |c: &mut Self, n: &ast::NumLit| {
            if let Some(what) = kind.refusal(key, n.num.value, &n.num.text) {
                c.range(file, n.span, &what);
            }
        };
        match (kind, v) {
            (Kind::Number(_) | Kind::NumberOrAuto { .. }, ParamValue::Number(n)) => {
                if kind.admits(n.num.value) {
                    return Some(Value::Num(n.num.clone()));
                }
                range_err(self, n);
                None
            }
            (Kind::Whole(w), ParamValue::Number(n)) => {
                if w.contains(n.num.value) {
                    return Some(Value::Whole(n.num.value as u64));
                }
                range_err(self, n);
                None
            }
            (Kind::Bool, ParamValue::Word(w)) if w.name == "true" || w.name == "false" => {
                Some(Value::Bool(w.name == "true"))
            }
            (
                Kind::Word {
                    words,
                    a_noun,
                    noun,
                    plural,
                },
                ParamValue::Word(w),
            ) => {
                if words.contains(&w.name.as_str()) {
                    return Some(Value::Word(w.name.clone()));
                }
                let list = words.join(", ");
                let help = match did_you_mean(&w.name, words) {
                    Some(k) => format!("did you mean `{k}`? The {plural} are {list}"),
                    None => format!("the {plural} are {list}"),
                };
                self.error(
                    word_code,
                    file,
                    w.span,
                    format!("unknown {noun} `{}`", w.name),
                    format!("not {a_noun}"),
                )
                .help = Some(help);
                None
            }
            (Kind::Widths(w), ParamValue::List { items, span }) => {
                if items.is_empty() {
                    self.range(
                        file,
                        *span,
                        &format!("`{key}` lists at least one layer width"),
                    );
                    return None;
                }
                let mut widths = Vec::new();
                for n in items {
                    if w.contains(n.num.value) {
                        widths.push(n.num.value as u32);
                    } else {
                        range_err(self, n);
                    }
                }
                (widths.len() == items.len()).then_some(Value::Widths(widths))
            }
            (Kind::NumberOrAuto { .. }, ParamValue::Auto { init: None, .. }) => {
                Some(Value::Auto(None))
            }
            (
                Kind::NumberOrAuto {
                    auto_init: true, ..
                },
                ParamValue::Auto { init: Some(n), .. },
            ) => {
                if kind.admits(n.num.value) {
                    return Some(Value::Auto(Some(n.num.clone())));
                }
                if let Some(what) = kind.init_refusal(key, n.num.value, &n.num.text) {
                    self.range(file, n.span, &what);
                }
                None
            }
            _ => {
                self.value_kind(file, key, v, &kind.wanted());
                None
            }
        }
    }

    /// `demos` and `scripted_starts` come from a scripted job, which `script` names; a
    /// `demo_ratio` or `demo_bc` without demonstrations would silently do nothing.
    fn levers_need_script(&mut self, file: usize, set: &model::ParamSet, seen: &[(&str, Span)]) {
        let at = |key: &str| seen.iter().find(|(k, _)| *k == key).map(|(_, s)| *s);
        let uses_script = set.demos.is_some_and(|n| n > 0)
            || set.scripted_starts.as_ref().is_some_and(|s| s.value > 0.0);
        if uses_script && set.script.is_none() {
            let span = at("demos")
                .filter(|_| set.demos.is_some_and(|n| n > 0))
                .or_else(|| at("scripted_starts"));
            if let Some(span) = span {
                self.error(
                    "kcac::params::script",
                    file,
                    span,
                    "demonstrations and scripted starts need the scripted job they come from"
                        .to_string(),
                    "no `script` in this set",
                )
                .help = Some(format!("add {}", {
                    let each = Script::NAMES.map(|n| format!("`script {n}`"));
                    keys::or_list(&each.each_ref().map(String::as_str))
                }));
            }
        }
        for key in ["demo_ratio", "demo_bc"] {
            let written = match key {
                "demo_ratio" => set.demo_ratio.is_some(),
                _ => set.demo_bc.is_some(),
            };
            let has_demos = set.demos.is_some_and(|n| n > 0);
            if has_demos || !written {
                continue;
            }
            if let Some(span) = at(key) {
                self.error(
                    "kcac::params::script",
                    file,
                    span,
                    format!("`{key}` without demonstrations has nothing to work on"),
                    "no `demos N` in this set",
                )
                .help = Some(format!(
                    "add `demos 20` (episodes of the script), or remove `{key}`"
                ));
            }
        }
    }

    pub(crate) fn params_pass(&mut self) -> Vec<model::ParamSet> {
        let block = Block::params();
        let mut out = Vec::new();
        for i in 0..self.params.len() {
            let d = self.params[i];
            let file = d.file;
            let mut set = model::ParamSet {
                name: d.node.name.name.clone(),
                doc: d.item.doc.clone(),
                loc: self.loc(file, d.node.name.span),
                ..model::ParamSet::default()
            };
            let mut seen: Vec<(&'static str, Span)> = Vec::new();
            let mut batch_at = None;
            let mut buffer_at = None;
            for e in &d.node.entries {
                let key = e.key.name.as_str();
                let Some(spec) = self.known_key(&block, &PARAMS, file, key, e.key.span, &mut seen)
                else {
                    continue;
                };
                set.keys.push((key.to_string(), self.loc(file, e.span)));
                let v = &e.value;
                let Some(value) = self.value(file, key, spec.kind, v, "kcac::params::value") else {
                    continue;
                };
                match spec.which {
                    Param::LearningRate => set.learning_rate = value.num(),
                    Param::Tau => set.tau = value.num(),
                    Param::Gamma => set.gamma = value.num(),
                    Param::EntCoef => {
                        set.ent_coef = match value {
                            Value::Num(value) => Some(EntCoef::Fixed { value }),
                            // Stable-Baselines' `auto` starts the learned coefficient at 1.
                            Value::Auto(init) => Some(EntCoef::Auto {
                                init: init
                                    .unwrap_or_else(|| Num::parse("1").expect("a valid literal")),
                            }),
                            _ => None,
                        }
                    }
                    Param::TargetEntropy => {
                        set.target_entropy = match value {
                            Value::Num(value) => Some(TargetEntropy::Value { value }),
                            Value::Auto(_) => Some(TargetEntropy::Auto),
                            _ => None,
                        }
                    }
                    Param::BatchSize => {
                        set.batch_size = value.count();
                        batch_at = Some(v.span());
                    }
                    Param::BufferSize => {
                        set.buffer_size = value.whole();
                        buffer_at = Some(v.span());
                    }
                    Param::LearningStarts => set.learning_starts = value.count(),
                    Param::TrainFreq => set.train_freq = value.count(),
                    Param::GradientSteps => set.gradient_steps = value.count(),
                    Param::Hidden => {
                        if let Value::Widths(w) = value {
                            set.hidden = Some(w);
                        }
                    }
                    Param::NStep => set.n_step = value.count(),
                    Param::CriticLayerNorm => {
                        if let Value::Bool(b) = value {
                            set.critic_layer_norm = Some(b);
                        }
                    }
                    Param::Script => {
                        if let Value::Word(w) = value {
                            set.script = Script::from_name(&w);
                        }
                    }
                    Param::Demos => set.demos = value.count(),
                    Param::DemoRatio => set.demo_ratio = value.num(),
                    Param::DemoBc => set.demo_bc = value.num(),
                    Param::ScriptedStarts => set.scripted_starts = value.num(),
                }
            }
            self.levers_need_script(file, &set, &seen);
            if let (Some(b), Some(n), Some(bs), Some(ns)) =
                (set.batch_size, set.buffer_size, batch_at, buffer_at)
            {
                if b as u64 > n {
                    self.error(
                        "kcac::value::range",
                        file,
                        bs,
                        format!("`batch_size` {b} is larger than `buffer_size` {n}"),
                        "batch here",
                    )
                    .secondary
                    .push(Label {
                        span: ns,
                        text: "buffer here".into(),
                    });
                }
            }
            out.push(set);
        }
        out
    }

    pub(crate) fn scene(&mut self) -> model::Scene {
        let mut scene = model::Scene::default();
        if self.scenes.len() > 1 {
            for k in 1..self.scenes.len() {
                let d = self.scenes[k];
                let first = self.scenes[0];
                let mut diag = super::diagnostic::Diagnostic::error(
                    "kcac::name::duplicate",
                    "a second `scene` block",
                )
                .at(&self.files[d.file], d.node.keyword, "declared again here");
                if first.file == d.file {
                    diag = diag.with_label(first.node.keyword, "first declared here");
                } else {
                    let f = &self.files[first.file];
                    let (line, col) = f.line_col(first.node.keyword.start);
                    diag = diag.with_help(format!(
                        "the first is at {}:{line}:{col}; a program has one scene",
                        f.name()
                    ));
                }
                self.push(diag);
            }
        }
        let Some(&d) = self.scenes.first() else {
            return scene;
        };
        scene.loc = Some(self.loc(d.file, d.node.keyword));
        let block = Block::scene();
        let mut seen: Vec<(&'static str, Span)> = Vec::new();
        let mut rate_at: Option<Span> = None;
        for s in &d.node.settings {
            let key = s.key.name.as_str();
            let Some(spec) = self.known_key(&block, &SCENE, d.file, key, s.key.span, &mut seen)
            else {
                continue;
            };
            // A setting's value is a number or a word: the params' reading of either.
            let v = match &s.value {
                ast::SettingValue::Number(n) => ParamValue::Number(n.clone()),
                ast::SettingValue::Word(w) => ParamValue::Word(w.clone()),
            };
            let Some(value) = self.value(d.file, key, spec.kind, &v, "kcac::scene::action") else {
                continue;
            };
            match spec.which {
                SceneKey::PhysicsHz => scene.physics_hz = value.count().unwrap_or(scene.physics_hz),
                SceneKey::SkipFrame => scene.skip_frame = value.count().unwrap_or(scene.skip_frame),
                SceneKey::Action => {
                    if let Value::Word(w) = value {
                        scene.action = ActionMode::from_name(&w).unwrap_or_default();
                    }
                }
                SceneKey::ActionRate => {
                    scene.action_rate = value.num();
                    rate_at = Some(v.span());
                }
            }
        }
        if let (Some(span), false) = (rate_at, scene.action.is_delta()) {
            self.error(
                "kcac::scene::action_rate",
                d.file,
                span,
                format!(
                    "`action_rate` has no meaning with `action {}`",
                    scene.action.as_str()
                ),
                "a rate for an absolute mode",
            )
            .help = Some(
                "a rate bounds a delta mode's change per second: use `action joint_deltas` \
                 (rad/s) or `action tip_deltas` (m/s), or remove it"
                    .into(),
            );
        }
        scene
    }
}
