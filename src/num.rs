//! Exact decimal literals: a number keeps the text it was written with, so that a plan
//! prints `1e-4` back as `1e-4` and golden plans stay byte-stable.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::value::RawValue;

/// A number as written in a source file, with its value.
///
/// `text` is always valid JSON number syntax (the lowering normalises `.5` to `0.5`), so it
/// serialises verbatim as a JSON number.
#[derive(Debug, Clone, PartialEq)]
pub struct Num {
    pub value: f64,
    pub text: String,
}

impl Num {
    /// A number from its text; `None` when the text is not a finite JSON-style number.
    pub fn parse(text: &str) -> Option<Num> {
        let value: f64 = text.parse().ok()?;
        if !value.is_finite() || serde_json::from_str::<serde_json::Number>(text).is_err() {
            return None;
        }
        Some(Num {
            value,
            text: text.to_string(),
        })
    }

    /// A number computed by the compiler (not written by a user): shortest round-trip text.
    pub fn computed(value: f64) -> Num {
        let mut text = format!("{value:?}");
        if text.ends_with(".0") {
            text.truncate(text.len() - 2);
        }
        Num { value, text }
    }

    /// The same number negated, keeping the written digits.
    pub fn negated(&self) -> Num {
        let text = match self.text.strip_prefix('-') {
            Some(rest) => rest.to_string(),
            None => format!("-{}", self.text),
        };
        Num {
            value: -self.value,
            text,
        }
    }
}

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match RawValue::from_string(self.text.clone()) {
            Ok(raw) => raw.serialize(s),
            Err(_) => self.value.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Num, D::Error> {
        // Ask for the raw text, as `Box<RawValue>` does, so that a number keeps its written
        // digits. Inside an internally tagged enum (`Expr`, `RewardItem`, ...) serde has
        // already buffered the value and can only offer the number itself: keep its value.
        d.deserialize_newtype_struct(RAW_VALUE_TOKEN, NumVisitor)
    }
}

/// serde_json's name for the raw-value protocol (`serde_json::value::RawValue`).
const RAW_VALUE_TOKEN: &str = "$serde_json::private::RawValue";

struct NumVisitor;

impl<'de> serde::de::Visitor<'de> for NumVisitor {
    type Value = Num;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a finite number")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Num, A::Error> {
        match map.next_key::<String>()? {
            Some(key) if key == RAW_VALUE_TOKEN => {
                let raw: String = map.next_value()?;
                let text = raw.trim();
                Num::parse(text).ok_or_else(|| {
                    A::Error::custom(format!("expected a finite number, found `{text}`"))
                })
            }
            _ => Err(A::Error::custom(
                "expected a finite number, found an object",
            )),
        }
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Num, D::Error> {
        d.deserialize_any(self)
    }

    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Num, E> {
        Ok(Num {
            value: v as f64,
            text: v.to_string(),
        })
    }

    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Num, E> {
        Ok(Num {
            value: v as f64,
            text: v.to_string(),
        })
    }

    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Num, E> {
        if v.is_finite() {
            Ok(Num::computed(v))
        } else {
            Err(E::custom(format!("expected a finite number, found {v}")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prints_back_as_written() {
        let n = Num::parse("1e-4").unwrap();
        assert_eq!(serde_json::to_string(&n).unwrap(), "1e-4");
        let back: Num = serde_json::from_str("1e-4").unwrap();
        assert_eq!(back, n);
        assert_eq!(n.negated().text, "-1e-4");
        assert_eq!(Num::computed(0.5).text, "0.5");
        assert_eq!(Num::computed(60.0).text, "60");
        assert!(Num::parse(".5").is_none());
        assert!(Num::parse("1e400").is_none());
    }

    #[test]
    fn reads_back_inside_tagged_enums() {
        // serde buffers internally tagged enums; the raw text is gone there, the value is not.
        #[derive(serde::Deserialize)]
        #[serde(tag = "kind")]
        enum Tagged {
            Term { weight: Num },
        }
        let Tagged::Term { weight } =
            serde_json::from_str(r#"{"kind":"Term","weight":1e-4}"#).unwrap();
        assert_eq!(weight.value, 1e-4);
        let Tagged::Term { weight } =
            serde_json::from_str(r#"{"kind":"Term","weight":-750}"#).unwrap();
        assert_eq!((weight.value, weight.text.as_str()), (-750.0, "-750"));
        assert!(serde_json::from_str::<Num>(r#"{"a": 1}"#).is_err());
        assert!(serde_json::from_str::<Num>(r#""1""#).is_err());
    }
}
