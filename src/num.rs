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
        let raw: Box<RawValue> = Deserialize::deserialize(d)?;
        let text = raw.get().trim();
        Num::parse(text)
            .ok_or_else(|| D::Error::custom(format!("expected a finite number, found `{text}`")))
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
}
