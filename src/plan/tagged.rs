//! Reading the plan's internally tagged enums (`{"op": "call", …}`, `{"kind": "metric", …}`)
//! without losing a [`Num`]'s written text.
//!
//! serde's derived `#[serde(tag = "…")]` deserializer buffers the object into its private
//! `Content` first, which parses every number to a double: `1e-4` would come back as
//! `0.0001`, and `Num`'s raw-text deserializer fails outright inside the buffer. Here the
//! object is read as (key, raw JSON text) pairs instead, the tag picks the variant, and the
//! other fields are read from their raw text by a derived struct (`deny_unknown_fields`, so
//! the messages stay serde's). Plans are JSON, so this only supports serde_json.

use crate::num::Num;
use crate::plan::ir::{Cmp, EntCoef, Metric, TargetEntropy, Transition};
use crate::reward::{Axis, BinaryOp, Builtin, Entity, Expr, RewardItem, UnaryOp};
use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use serde_json::value::RawValue;
use std::cell::Cell;
use std::fmt;

/// Nested tagged values are read by nested parsers, each with serde_json's own recursion
/// limit; this bounds the nesting across them (a plan's expressions are far shallower).
const MAX_NESTING: u32 = 128;

thread_local! {
    static DEPTH: Cell<u32> = const { Cell::new(0) };
}

/// An object's fields as raw JSON text, in order.
struct RawObject(Vec<(String, Box<RawValue>)>);

impl<'de> Deserialize<'de> for RawObject {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawObject;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<RawObject, A::Error> {
                let mut fields = Vec::new();
                while let Some(k) = m.next_key::<String>()? {
                    let v: Box<RawValue> = m.next_value()?;
                    fields.push((k, v));
                }
                Ok(RawObject(fields))
            }
        }
        d.deserialize_map(V)
    }
}

/// The tag's value and the object without it (as JSON text).
fn split<'de, D: Deserializer<'de>>(d: D, tag: &'static str) -> Result<(String, String), D::Error> {
    let obj = RawObject::deserialize(d)?;
    let mut found = None;
    let mut rest = String::from("{");
    for (k, v) in obj.0 {
        if k == tag {
            if found.is_some() {
                return Err(de::Error::duplicate_field(tag));
            }
            let value: String = serde_json::from_str(v.get()).map_err(|_| {
                de::Error::custom(format!("`{tag}` must be a string, found {}", v.get()))
            })?;
            found = Some(value);
        } else {
            if rest.len() > 1 {
                rest.push(',');
            }
            rest.push_str(&serde_json::to_string(&k).expect("a string serializes"));
            rest.push(':');
            rest.push_str(v.get());
        }
    }
    rest.push('}');
    let tag_value = found.ok_or_else(|| de::Error::missing_field(tag))?;
    Ok((tag_value, rest))
}

/// Read a variant's fields from their text, reporting errors without the inner position
/// (the outer parser adds its own).
fn fields<T: DeserializeOwned, E: de::Error>(variant: &str, text: &str) -> Result<T, E> {
    let depth = DEPTH.with(|c| {
        let d = c.get() + 1;
        c.set(d);
        d
    });
    let result = if depth > MAX_NESTING {
        Err(E::custom("nested too deeply"))
    } else {
        serde_json::from_str(text).map_err(|e| {
            let s = e.to_string();
            let s = s
                .rfind(" at line ")
                .map_or(s.as_str(), |i| &s[..i])
                .to_string();
            E::custom(format!("in `{variant}`: {s}"))
        })
    };
    DEPTH.with(|c| c.set(c.get() - 1));
    result
}

impl<'de> Deserialize<'de> for Expr {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Expr, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct NumF {
            value: Num,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Vec3F {
            items: Vec<Expr>,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct EntityF {
            entity: Entity,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct FieldF {
            of: Box<Expr>,
            axis: Axis,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct UnaryF {
            unary: UnaryOp,
            arg: Box<Expr>,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct BinaryF {
            binary: BinaryOp,
            lhs: Box<Expr>,
            rhs: Box<Expr>,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct CallF {
            call: Builtin,
            args: Vec<Expr>,
        }
        let (op, rest) = split(d, "op")?;
        Ok(match op.as_str() {
            "num" => Expr::Num {
                value: fields::<NumF, D::Error>(&op, &rest)?.value,
            },
            "vec3" => Expr::Vec3 {
                items: fields::<Vec3F, D::Error>(&op, &rest)?.items,
            },
            "entity" => Expr::Entity {
                entity: fields::<EntityF, D::Error>(&op, &rest)?.entity,
            },
            "field" => {
                let f: FieldF = fields(&op, &rest)?;
                Expr::Field {
                    of: f.of,
                    axis: f.axis,
                }
            }
            "unary" => {
                let f: UnaryF = fields(&op, &rest)?;
                Expr::Unary {
                    unary: f.unary,
                    arg: f.arg,
                }
            }
            "binary" => {
                let f: BinaryF = fields(&op, &rest)?;
                Expr::Binary {
                    binary: f.binary,
                    lhs: f.lhs,
                    rhs: f.rhs,
                }
            }
            "call" => {
                let f: CallF = fields(&op, &rest)?;
                Expr::Call {
                    call: f.call,
                    args: f.args,
                }
            }
            other => {
                return Err(de::Error::unknown_variant(
                    other,
                    &["num", "vec3", "entity", "field", "unary", "binary", "call"],
                ))
            }
        })
    }
}

impl<'de> Deserialize<'de> for RewardItem {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<RewardItem, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct TermF {
            weight: Num,
            component: String,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct GateF {
            when: Expr,
            then: Vec<RewardItem>,
            otherwise: Vec<RewardItem>,
        }
        let (kind, rest) = split(d, "kind")?;
        Ok(match kind.as_str() {
            "term" => {
                let f: TermF = fields(&kind, &rest)?;
                RewardItem::Term {
                    weight: f.weight,
                    component: f.component,
                }
            }
            "gate" => {
                let f: GateF = fields(&kind, &rest)?;
                RewardItem::Gate {
                    when: f.when,
                    then: f.then,
                    otherwise: f.otherwise,
                }
            }
            other => return Err(de::Error::unknown_variant(other, &["term", "gate"])),
        })
    }
}

impl<'de> Deserialize<'de> for Transition {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Transition, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct EpisodesF {
            episodes: u32,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct MetricF {
            metric: Metric,
            cmp: Cmp,
            threshold: Num,
            window: u32,
            at_most: u32,
        }
        let (kind, rest) = split(d, "kind")?;
        Ok(match kind.as_str() {
            "episodes" => Transition::Episodes {
                episodes: fields::<EpisodesF, D::Error>(&kind, &rest)?.episodes,
            },
            "metric" => {
                let f: MetricF = fields(&kind, &rest)?;
                Transition::Metric {
                    metric: f.metric,
                    cmp: f.cmp,
                    threshold: f.threshold,
                    window: f.window,
                    at_most: f.at_most,
                }
            }
            other => return Err(de::Error::unknown_variant(other, &["episodes", "metric"])),
        })
    }
}

impl<'de> Deserialize<'de> for EntCoef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<EntCoef, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct FixedF {
            value: Num,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct AutoF {
            init: Num,
        }
        let (mode, rest) = split(d, "mode")?;
        Ok(match mode.as_str() {
            "fixed" => EntCoef::Fixed {
                value: fields::<FixedF, D::Error>(&mode, &rest)?.value,
            },
            "auto" => EntCoef::Auto {
                init: fields::<AutoF, D::Error>(&mode, &rest)?.init,
            },
            other => return Err(de::Error::unknown_variant(other, &["fixed", "auto"])),
        })
    }
}

impl<'de> Deserialize<'de> for TargetEntropy {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<TargetEntropy, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct AutoF {}
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct ValueF {
            value: Num,
        }
        let (mode, rest) = split(d, "mode")?;
        Ok(match mode.as_str() {
            "auto" => {
                let AutoF {} = fields(&mode, &rest)?;
                TargetEntropy::Auto
            }
            "value" => TargetEntropy::Value {
                value: fields::<ValueF, D::Error>(&mode, &rest)?.value,
            },
            other => return Err(de::Error::unknown_variant(other, &["auto", "value"])),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<T: serde::Serialize + DeserializeOwned + PartialEq + fmt::Debug>(v: &T) {
        let text = serde_json::to_string(v).unwrap();
        let back: T = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(&back, v);
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
    }

    fn n(t: &str) -> Num {
        Num::parse(t).unwrap()
    }

    #[test]
    fn written_numbers_survive_tagged_enums() {
        let e = Expr::Call {
            call: Builtin::Clamp,
            args: vec![
                Expr::Binary {
                    binary: BinaryOp::Sub,
                    lhs: Box::new(Expr::Num { value: n("1") }),
                    rhs: Box::new(Expr::Field {
                        of: Box::new(Expr::Entity {
                            entity: Entity::Block2,
                        }),
                        axis: Axis::Z,
                    }),
                },
                Expr::Num { value: n("0.30") },
                Expr::Unary {
                    unary: UnaryOp::Neg,
                    arg: Box::new(Expr::Num { value: n("1e-4") }),
                },
            ],
        };
        round_trip(&e);
        round_trip(&vec![RewardItem::Gate {
            when: e.clone(),
            then: vec![RewardItem::Term {
                weight: n("-750"),
                component: "end".into(),
            }],
            otherwise: vec![],
        }]);
        round_trip(&Transition::Metric {
            metric: Metric::Success,
            cmp: Cmp::Ge,
            threshold: n("0.90"),
            window: 5,
            at_most: 9,
        });
        round_trip(&Transition::Episodes { episodes: 3 });
        round_trip(&EntCoef::Auto { init: n("1e-1") });
        round_trip(&EntCoef::Fixed { value: n("1E-3") });
        round_trip(&TargetEntropy::Auto);
        round_trip(&TargetEntropy::Value { value: n("-9") });
    }

    #[test]
    fn tag_order_and_errors() {
        // The tag need not come first.
        let e: Expr = serde_json::from_str(r#"{"value": 2.50, "op": "num"}"#).unwrap();
        assert_eq!(e, Expr::Num { value: n("2.50") });
        let err = |t: &str| serde_json::from_str::<Expr>(t).unwrap_err().to_string();
        assert!(err(r#"{"value": 1}"#).contains("missing field `op`"));
        assert!(err(r#"{"op": "nope"}"#).contains("unknown variant `nope`"));
        assert!(err(r#"{"op": "num", "value": 1, "x": 2}"#).contains("unknown field `x`"));
        assert!(err(r#"{"op": 3}"#).contains("`op` must be a string"));
        // Deep nesting is refused, not a stack overflow.
        let deep = format!(
            "{}{}",
            r#"{"op": "unary", "unary": "neg", "arg": "#.repeat(400),
            r#"{"op": "num", "value": 1}"#
        ) + &"}".repeat(400);
        assert!(err(&deep).contains("nested too deeply") || err(&deep).contains("recursion limit"));
    }
}
